#include "gx/seg/volume_io.hpp"

#include <unistd.h>

#include <itkImageIOBase.h>
#include <itkMetaImageIO.h>
#include <itkNrrdImageIO.h>
#include <tiffio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "gx/atomic_file.hpp"
#include "gx/errors.hpp"

namespace fs = std::filesystem;

namespace gx::seg {
namespace {

std::string g_tiff_error;
void tiff_error_handler(const char*, const char* fmt, va_list ap) {
  char buf[512];
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  g_tiff_error = buf;
}
void tiff_warning_handler(const char*, const char*, va_list) {}  // ImageJ tags raise warnings
struct TiffHandlers {
  TiffHandlers() {
    TIFFSetErrorHandler(tiff_error_handler);
    TIFFSetWarningHandler(tiff_warning_handler);
  }
};
void install_tiff_handlers() { static TiffHandlers h; }

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}
std::string extension(const std::string& path) { return lower(fs::path(path).extension().string()); }
bool is_tiff_ext(const std::string& e) { return e == ".tif" || e == ".tiff"; }

// Canonical unit names; empty for unknown.
std::string canonical_unit(std::string u) {
  u = lower(u);
  if (u == "mm" || u == "millimeter" || u == "millimetre") return "mm";
  if (u == "um" || u == "micron" || u == "microns" || u == "micrometer" || u == "micrometre" ||
      u == "\\u00b5m" || u == "\xc2\xb5m" || u == "\xb5m")
    return "um";
  if (u == "cm" || u == "centimeter") return "cm";
  if (u == "m" || u == "meter" || u == "metre") return "m";
  if (u == "nm" || u == "nanometer") return "nm";
  return "";
}

struct TiffPage {
  uint32_t w = 0, h = 0;
  uint16_t bps = 0, spp = 1, fmt = SAMPLEFORMAT_UINT, compression = COMPRESSION_NONE;
  bool tiled = false;
};

TiffPage page_info(TIFF* t) {
  TiffPage p;
  TIFFGetField(t, TIFFTAG_IMAGEWIDTH, &p.w);
  TIFFGetField(t, TIFFTAG_IMAGELENGTH, &p.h);
  TIFFGetFieldDefaulted(t, TIFFTAG_BITSPERSAMPLE, &p.bps);
  TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLESPERPIXEL, &p.spp);
  TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLEFORMAT, &p.fmt);
  TIFFGetFieldDefaulted(t, TIFFTAG_COMPRESSION, &p.compression);
  p.tiled = TIFFIsTiled(t);
  return p;
}

void check_page(const TiffPage& p, const std::string& file) {
  if (p.spp != 1)
    throw InputError(file, "RGB or multi-channel image (" + std::to_string(p.spp) +
                               " samples per pixel); a grey-value volume is needed");
  const bool ok = (p.fmt == SAMPLEFORMAT_UINT && (p.bps == 8 || p.bps == 16)) ||
                  (p.fmt == SAMPLEFORMAT_INT && (p.bps == 8 || p.bps == 16)) ||
                  (p.fmt == SAMPLEFORMAT_IEEEFP && p.bps == 32);
  if (!ok)
    throw InputError(file, "unsupported sample type (" + std::to_string(p.bps) +
                               " bits, format " + std::to_string(p.fmt) +
                               "); 8/16-bit integer or 32-bit float expected");
  if (p.w == 0 || p.h == 0) throw InputError(file, "empty image (zero width or height)");
}

// Voxel size and stack shape from the ImageJ description / OME-XML / resolution tags.
struct TiffMeta {
  std::array<double, 3> spacing{1, 1, 1};
  std::string unit;
  bool known_xy = false, known_z = false;
  int channels = 1, frames = 1;
};

double find_number(const std::string& s, const std::string& key, bool* found) {
  std::regex re(key + "\\s*=\\s*\"?([-+0-9.eE]+)");
  std::smatch m;
  if (std::regex_search(s, m, re)) {
    *found = true;
    return std::atof(m[1].str().c_str());
  }
  *found = false;
  return 0;
}
std::string find_word(const std::string& s, const std::string& key) {
  std::regex re(key + "\\s*=\\s*\"?([^\"\\s\\n]+)");
  std::smatch m;
  if (std::regex_search(s, m, re)) return m[1].str();
  return "";
}

TiffMeta tiff_meta(TIFF* t) {
  TiffMeta meta;
  char* desc = nullptr;
  std::string d;
  if (TIFFGetField(t, TIFFTAG_IMAGEDESCRIPTION, &desc) && desc) d = desc;
  bool f = false;
  if (d.rfind("ImageJ=", 0) == 0) {
    double v = find_number(d, "spacing", &f);
    if (f && v > 0) { meta.spacing[2] = v; meta.known_z = true; }
    meta.unit = canonical_unit(find_word(d, "unit"));
    double c = find_number(d, "channels", &f);
    if (f) meta.channels = int(c);
    double fr = find_number(d, "frames", &f);
    if (f) meta.frames = int(fr);
  } else if (d.find("<OME") != std::string::npos || d.find("<?xml") != std::string::npos) {
    double px = find_number(d, "PhysicalSizeX", &f);
    if (f && px > 0) { meta.spacing[0] = px; meta.known_xy = true; }
    double py = find_number(d, "PhysicalSizeY", &f);
    meta.spacing[1] = (f && py > 0) ? py : meta.spacing[0];
    double pz = find_number(d, "PhysicalSizeZ", &f);
    if (f && pz > 0) { meta.spacing[2] = pz; meta.known_z = true; }
    std::string u = find_word(d, "PhysicalSizeXUnit");
    meta.unit = u.empty() ? "um" : canonical_unit(u);  // OME default unit: micrometre
    double c = find_number(d, "SizeC", &f);
    if (f) meta.channels = int(c);
    double tt = find_number(d, "SizeT", &f);
    if (f) meta.frames = int(tt);
    return meta;
  }
  float xr = 0, yr = 0;
  uint16_t ru = RESUNIT_NONE;
  TIFFGetFieldDefaulted(t, TIFFTAG_RESOLUTIONUNIT, &ru);
  if (TIFFGetField(t, TIFFTAG_XRESOLUTION, &xr) && xr > 0) {
    if (!TIFFGetField(t, TIFFTAG_YRESOLUTION, &yr) || yr <= 0) yr = xr;
    // ImageJ stores pixels per `unit` with ResolutionUnit NONE; a plain TIFF uses inch/cm.
    double ux = 1.0 / xr, uy = 1.0 / yr;
    if (!meta.unit.empty() && ru == RESUNIT_NONE) {
      meta.spacing[0] = ux; meta.spacing[1] = uy; meta.known_xy = true;
    } else if (ru == RESUNIT_CENTIMETER) {
      meta.spacing[0] = ux * 10; meta.spacing[1] = uy * 10; meta.unit = "mm"; meta.known_xy = true;
    } else if (ru == RESUNIT_INCH && xr != 72.0f && xr != 96.0f && xr != 300.0f) {
      // 72/96/300 dpi are display defaults, not a voxel size.
      meta.spacing[0] = ux * 25.4; meta.spacing[1] = uy * 25.4; meta.unit = "mm"; meta.known_xy = true;
    }
  }
  if (meta.known_xy && !meta.known_z) meta.spacing[2] = meta.spacing[0];
  return meta;
}

// Files of a slice series: a printf pattern with %d, or a folder of *.tif/*.tiff (natural order).
std::vector<std::string> series_files(const std::string& path) {
  std::vector<std::string> files;
  if (fs::is_directory(path)) {
    for (const auto& e : fs::directory_iterator(path))
      if (e.is_regular_file() && is_tiff_ext(extension(e.path().string()))) files.push_back(e.path().string());
    auto key = [](const std::string& s) {
      std::string name = fs::path(s).filename().string();
      std::smatch m;
      static const std::regex num("([0-9]+)[^0-9]*$");
      long long n = std::regex_search(name, m, num) ? std::atoll(m[1].str().c_str()) : -1;
      return std::make_pair(n, name);
    };
    std::sort(files.begin(), files.end(), [&](const std::string& a, const std::string& b) { return key(a) < key(b); });
    if (files.empty()) throw InputError(path, "folder holds no .tif/.tiff slices");
    return files;
  }
  if (path.find('%') != std::string::npos) {
    int first = -1;
    for (int i = 0; i < 100000 && (first < 0 ? i < 2 : true); ++i) {
      char buf[4096];
      std::snprintf(buf, sizeof buf, path.c_str(), i);
      if (fs::exists(buf)) {
        if (first < 0) first = i;
        files.push_back(buf);
      } else if (first >= 0) {
        break;
      }
    }
    if (files.empty()) throw InputError(path, "no file matches the slice pattern (tried indices 0 and 1)");
    return files;
  }
  return {path};
}

struct TiffSource {
  std::vector<std::string> files;  // one multi-page file, or one file per slice
  std::vector<std::pair<int, int>> pages;  // (file index, directory) per z
  TiffPage page;
  TiffMeta meta;
};

TIFF* open_tiff(const std::string& file) {
  install_tiff_handlers();
  g_tiff_error.clear();
  TIFF* t = TIFFOpen(file.c_str(), "r");
  if (!t) throw InputError(file, "not a readable TIFF file" + (g_tiff_error.empty() ? "" : " (" + g_tiff_error + ")"));
  return t;
}

TiffSource scan_tiff(const std::string& path) {
  TiffSource src;
  src.files = series_files(path);
  std::string dir_error;
  for (std::size_t fi = 0; fi < src.files.size(); ++fi) {
    const std::string& file = src.files[fi];
    TIFF* t = open_tiff(file);
    int dir = 0;
    do {
      TiffPage p = page_info(t);
      check_page(p, file);
      if (src.pages.empty()) {
        src.page = p;
        src.meta = tiff_meta(t);
      } else if (p.w != src.page.w || p.h != src.page.h || p.bps != src.page.bps || p.fmt != src.page.fmt) {
        TIFFClose(t);
        throw InputError(file, "page " + std::to_string(src.pages.size()) + " differs in size or type from the first page");
      }
      src.pages.emplace_back(int(fi), dir);
      ++dir;
    } while (TIFFReadDirectory(t));
    if (!g_tiff_error.empty()) dir_error = g_tiff_error;
    TIFFClose(t);
  }
  g_tiff_error = dir_error;
  const std::string& f0 = src.files.front();
  if (src.files.size() == 1) {
    // A multi-page file cut short loses its last directories: compare with the ImageJ page count.
    TIFF* t = open_tiff(f0);
    char* desc = nullptr;
    std::string d;
    if (TIFFGetField(t, TIFFTAG_IMAGEDESCRIPTION, &desc) && desc) d = desc;
    TIFFClose(t);
    bool f = false;
    const double images = d.rfind("ImageJ=", 0) == 0 ? find_number(d, "images", &f) : 0;
    if (f && images > double(src.pages.size()) && src.pages.size() == 1)
      throw InputError(f0, "2D image (a single readable page; the ImageJ header mentions " + std::to_string(int(images)) +
                               " images): a 3D volume is needed");
    if (f && images > double(src.pages.size()))
      throw InputError(f0, "truncated: the ImageJ header declares " + std::to_string(int(images)) + " images but only " +
                               std::to_string(src.pages.size()) + " pages are readable");
  }
  if (!g_tiff_error.empty() && src.pages.size() >= 1)
    throw InputError(f0, "truncated or corrupt TIFF (" + g_tiff_error + ")");
  if (src.meta.channels > 1 || src.meta.frames > 1)
    throw InputError(f0, "4D or multi-channel stack (channels=" + std::to_string(src.meta.channels) +
                             ", frames=" + std::to_string(src.meta.frames) + "); one 3D grey-value volume is needed");
  if (src.pages.size() < 2)
    throw InputError(f0, "2D image (a single slice); a 3D volume needs several slices");
  return src;
}

VolumeInfo tiff_info(const TiffSource& s) {
  VolumeInfo v;
  v.nx = int(s.page.w);
  v.ny = int(s.page.h);
  v.nz = int(s.pages.size());
  v.bits = s.page.bps;
  v.is_float = s.page.fmt == SAMPLEFORMAT_IEEEFP;
  v.spacing = s.meta.spacing;
  v.unit = s.meta.unit;
  v.spacing_known = s.meta.known_xy && !s.meta.unit.empty();
  return v;
}

double file_size(const std::string& f) {
  std::error_code ec;
  auto n = fs::file_size(f, ec);
  return ec ? 0.0 : double(n);
}

void check_memory(const std::string& file, double voxels, double bytes_per_voxel, double limit) {
  const double need = voxels * bytes_per_voxel;
  const double avail = limit > 0 ? limit : available_memory_bytes();
  if (!(need < avail)) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "volume of %.3g voxels needs about %.1f GiB but only %.1f GiB of memory is available "
                  "(use --slab or --slab-height to bound memory)",
                  voxels, need / 1073741824.0, avail / 1073741824.0);
    throw InputError(file, buf);
  }
}

template <typename T>
void convert_row(const unsigned char* src, float* dst, std::size_t n) {
  const T* p = reinterpret_cast<const T*>(src);
  for (std::size_t i = 0; i < n; ++i) dst[i] = static_cast<float>(p[i]);
}

void convert(const unsigned char* src, float* dst, std::size_t n, int bps, int fmt) {
  if (fmt == SAMPLEFORMAT_IEEEFP) convert_row<float>(src, dst, n);
  else if (fmt == SAMPLEFORMAT_INT && bps == 8) convert_row<int8_t>(src, dst, n);
  else if (fmt == SAMPLEFORMAT_INT) convert_row<int16_t>(src, dst, n);
  else if (bps == 8) convert_row<uint8_t>(src, dst, n);
  else convert_row<uint16_t>(src, dst, n);
}

void read_tiff_pages(const TiffSource& s, Volume& v, int zb, int ze) {
  const std::size_t w = s.page.w, h = s.page.h;
  int open_file = -1;
  TIFF* t = nullptr;
  for (int z = zb; z < ze; ++z) {
    auto [fi, dir] = s.pages[z];
    const std::string& file = s.files[fi];
    if (fi != open_file) {
      if (t) TIFFClose(t);
      t = open_tiff(file);
      open_file = fi;
    }
    if (!TIFFSetDirectory(t, tdir_t(dir))) {
      TIFFClose(t);
      throw InputError(file, "cannot read page " + std::to_string(z));
    }
    float* out = v.data.data() + std::size_t(z - zb) * w * h;
    g_tiff_error.clear();
    if (s.page.tiled) {
      uint32_t tw = 0, th = 0;
      TIFFGetField(t, TIFFTAG_TILEWIDTH, &tw);
      TIFFGetField(t, TIFFTAG_TILELENGTH, &th);
      std::vector<unsigned char> tile(TIFFTileSize(t));
      std::vector<float> ftile(std::size_t(tw) * th);
      for (uint32_t y0 = 0; y0 < h; y0 += th)
        for (uint32_t x0 = 0; x0 < w; x0 += tw) {
          if (TIFFReadTile(t, tile.data(), x0, y0, 0, 0) < 0) {
            TIFFClose(t);
            throw InputError(file, "truncated or corrupt tile data on page " + std::to_string(z));
          }
          convert(tile.data(), ftile.data(), ftile.size(), s.page.bps, s.page.fmt);
          for (uint32_t y = y0; y < std::min(h, std::size_t(y0 + th)); ++y)
            for (uint32_t x = x0; x < std::min(w, std::size_t(x0 + tw)); ++x)
              out[y * w + x] = ftile[std::size_t(y - y0) * tw + (x - x0)];
        }
    } else {
      std::vector<unsigned char> line(TIFFScanlineSize(t));
      for (uint32_t y = 0; y < h; ++y) {
        if (TIFFReadScanline(t, line.data(), y, 0) < 0) {
          TIFFClose(t);
          throw InputError(file, "truncated or corrupt image data on page " + std::to_string(z) +
                                     (g_tiff_error.empty() ? "" : " (" + g_tiff_error + ")"));
        }
        convert(line.data(), out + y * w, w, s.page.bps, s.page.fmt);
      }
    }
  }
  if (t) TIFFClose(t);
}

// The counts of a MetaImage or NRRD header, checked before ITK parses it: MetaIO took
// "NDims = 77777777777777777777777" for a dimension count and did not return (found by AFL++,
// tests/fuzz/fuzz_volume_mha). NDims / dimension must be 3 or 4 and DimSize / sizes as many
// integers in [1, 2^20].
void precheck_header(const std::string& path, bool nrrd) {
  std::ifstream h(path, std::ios::binary);
  std::string line;
  long ndims = -1;
  std::vector<std::string> sizes;
  auto words = [](const std::string& v) {
    std::istringstream is(v);
    std::vector<std::string> w;
    for (std::string t; is >> t;) w.push_back(t);
    return w;
  };
  auto small_int = [](const std::string& t, long lo, long hi, long* out) {
    if (t.empty() || t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos) return false;
    *out = std::stol(t);
    return *out >= lo && *out <= hi;
  };
  for (int n = 0; n < 200 && std::getline(h, line); ++n) {
    if (nrrd && line.empty()) break;  // end of an attached NRRD header
    const std::string l = lower(line);
    const auto sep = line.find_first_of(nrrd ? ":" : "=");
    if (sep == std::string::npos) continue;
    std::string key = l.substr(0, sep);
    while (!key.empty() && (key.back() == ' ' || key.back() == '\t')) key.pop_back();
    const std::string value = line.substr(sep + 1);
    if (key == (nrrd ? "dimension" : "ndims")) {
      const auto w = words(value);
      if (w.size() != 1 || !small_int(w[0], 3, 4, &ndims))
        throw InputError(path, std::string(nrrd ? "dimension" : "NDims") + " = '" + value.substr(0, 40) +
                                   "' in the header, not 3 (a 3D volume is needed)");
    }
    if (key == (nrrd ? "sizes" : "dimsize")) sizes = words(value);
    if (!nrrd && key == "elementdatafile") break;  // the data follow
  }
  if (ndims < 0) return;  // ITK reports a missing count itself
  long v = 0;
  if (static_cast<long>(sizes.size()) != ndims)
    throw InputError(path, "the header gives " + std::to_string(sizes.size()) + " sizes for " + std::to_string(ndims) +
                               " dimensions");
  for (const auto& t : sizes)
    if (!small_int(t, 1, 1L << 20, &v))
      throw InputError(path, "size '" + t.substr(0, 40) + "' in the header is not an integer in [1, 1048576]");
}

// NRRD / MetaImage through ITK's ImageIO (no templates: quick to compile).
itk::ImageIOBase::Pointer itk_io(const std::string& path) {
  const std::string e = extension(path);
  precheck_header(path, e == ".nrrd" || e == ".nhdr");
  itk::ImageIOBase::Pointer io;
  if (e == ".nrrd" || e == ".nhdr") io = itk::NrrdImageIO::New();
  else io = itk::MetaImageIO::New();
  if (!io->CanReadFile(path.c_str())) throw InputError(path, "not a readable " + std::string(e == ".nrrd" || e == ".nhdr" ? "NRRD" : "MetaImage") + " file");
  io->SetFileName(path);
  try {
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& ex) {
    throw InputError(path, std::string("unreadable header: ") + ex.GetDescription());
  }
  return io;
}

VolumeInfo itk_info(itk::ImageIOBase* io, const std::string& path) {
  VolumeInfo v;
  const unsigned nd = io->GetNumberOfDimensions();
  if (io->GetNumberOfComponents() != 1)
    throw InputError(path, "multi-component (RGB/vector) image; a grey-value volume is needed");
  if (nd < 3) throw InputError(path, "2D image; a 3D volume is needed");
  if (nd > 3 && io->GetDimensions(3) > 1) throw InputError(path, std::to_string(nd) + "D image; a 3D volume is needed");
  // Sizes from the header, checked before they size anything ("DimSize -4" reached ITK as 2^64 - 4).
  for (unsigned d = 0; d < 3; ++d) {
    const auto n = static_cast<unsigned long long>(io->GetDimensions(d));
    if (n < 1 || n > (1ull << 20))
      throw InputError(path, "dimension " + std::to_string(d) + " of the header is " +
                                 std::to_string(n >= (1ull << 31) ? static_cast<long long>(static_cast<int>(n))
                                                                  : static_cast<long long>(n)) +
                                 ", not in [1, 1048576]");
  }
  v.nx = int(io->GetDimensions(0));
  v.ny = int(io->GetDimensions(1));
  v.nz = int(io->GetDimensions(2));
  if (io->GetDimensions(2) < 2) throw InputError(path, "2D image (a single slice); a 3D volume is needed");
  using C = itk::IOComponentEnum;
  switch (io->GetComponentType()) {
    case C::UCHAR: case C::CHAR: v.bits = 8; break;
    case C::USHORT: case C::SHORT: v.bits = 16; break;
    case C::FLOAT: v.bits = 32; v.is_float = true; break;
    case C::DOUBLE: v.bits = 64; v.is_float = true; break;
    case C::UINT: case C::INT: v.bits = 32; break;
    default: throw InputError(path, "unsupported voxel type");
  }
  // Absurd or truncated headers: uncompressed voxel data must fit in its file (checked before any
  // allocation).
  {
    const double need = double(v.nx) * v.ny * v.nz * (v.bits / 8.0);
    std::ifstream h(path, std::ios::binary);
    std::string line, data_file;
    bool compressed = false;
    for (int n = 0; n < 200 && std::getline(h, line); ++n) {
      const std::string l = lower(line);
      if (l.find("compresseddata") == 0 && l.find("true") != std::string::npos) compressed = true;
      if (l.find("encoding:") == 0 && l.find("raw") == std::string::npos) compressed = true;
      auto key = l.find("elementdatafile");
      if (key == 0 || l.find("data file:") == 0 || l.find("datafile:") == 0) {
        auto eq = line.find_first_of("=:");
        std::string f = line.substr(eq + 1);
        f.erase(0, f.find_first_not_of(" \t"));
        while (!f.empty() && (f.back() == '\r' || f.back() == ' ')) f.pop_back();
        data_file = f;
        if (key == 0) break;  // MetaImage: the data follow this line
      }
    }
    // A separate data file must be a readable regular file ("ElementDataFile = /etc" read as
    // zeros and was reported as a constant volume).
    if (!data_file.empty() && lower(data_file) != "local") {
      const fs::path df = fs::path(data_file).is_absolute() ? fs::path(data_file) : fs::path(path).parent_path() / data_file;
      std::error_code ec;
      if (!fs::is_regular_file(df, ec))
        throw InputError(path, "its data file " + df.string() + (fs::exists(df, ec) ? " is not a regular file" : " does not exist"));
      if (::access(df.c_str(), R_OK) != 0) throw InputError(path, "its data file " + df.string() + " cannot be read");
    }
    if (!compressed) {
      std::string df = path;
      if (!data_file.empty() && lower(data_file) != "local") df = (fs::path(path).parent_path() / data_file).string();
      const double have = file_size(df);
      if (have > 0 && need > have)
        throw InputError(path, "header declares " + std::to_string(v.nx) + "x" + std::to_string(v.ny) + "x" + std::to_string(v.nz) +
                                   " voxels (" + std::to_string(need / 1048576.0) + " MiB) but the data file holds only " +
                                   std::to_string(have / 1048576.0) + " MiB (truncated or absurd header)");
    }
  }
  for (int i = 0; i < 3; ++i) v.spacing[i] = io->GetSpacing(i);
  // ITK reports spacing 1 when the header has none; 1 mm voxels are implausible for bead scans.
  v.spacing_known = !(v.spacing[0] == 1.0 && v.spacing[1] == 1.0 && v.spacing[2] == 1.0);
  v.unit = v.spacing_known ? "mm" : "";
  return v;
}

// Where the voxels of an uncompressed NRRD / MetaImage file lie, so that a z-range can be read
// without the rest: data file, byte offset of voxel 0, byte order. Returns false (read everything
// through ITK) for compressed data, lists/patterns of data files and line skips.
struct RawLayout {
  std::string file;
  double offset = 0;
  bool big_endian = false;
};
bool raw_layout(const std::string& path, double data_bytes, RawLayout& out) {
  std::ifstream h(path, std::ios::binary);
  if (!h) return false;
  const std::string e = extension(path);
  const bool meta = e == ".mha" || e == ".mhd";
  std::string line, data_file;
  bool compressed = false, attached = true;
  double skip = 0;
  for (int n = 0; n < 400 && std::getline(h, line); ++n) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!meta && line.empty()) break;  // NRRD: the blank line ends the header
    const std::string l = lower(line);
    const auto sep = line.find_first_of(meta ? "=" : ":");
    if (sep == std::string::npos) continue;
    std::string key = l.substr(0, sep), val = line.substr(sep + 1);
    while (!key.empty() && key.back() == ' ') key.pop_back();
    if (!meta && !val.empty() && val[0] == '=') continue;  // NRRD key/value pairs ("key:=value")
    val.erase(0, val.find_first_not_of(" \t"));
    const std::string lv = lower(val);
    if (meta) {
      if (key == "compresseddata" && lv == "true") compressed = true;
      if ((key == "binarydatabyteordermsb" || key == "elementbyteordermsb") && lv == "true") out.big_endian = true;
      if (key == "headersize") skip = std::atof(val.c_str());
      if (key == "elementdatafile") {
        if (lv != "local") {
          if (lv.rfind("list", 0) == 0 || val.find('%') != std::string::npos || val.find(' ') != std::string::npos) return false;
          attached = false;
          data_file = val;
        }
        break;  // MetaImage: the data follow this line
      }
    } else {
      if (key == "encoding" && lv != "raw") compressed = true;
      if (key == "endian" && lv == "big") out.big_endian = true;
      if (key == "byte skip" || key == "byteskip") skip = std::atof(val.c_str());
      if ((key == "line skip" || key == "lineskip") && std::atof(val.c_str()) != 0) return false;
      if (key == "data file" || key == "datafile") {
        if (lv.rfind("list", 0) == 0 || val.find('%') != std::string::npos || val.find(' ') != std::string::npos) return false;
        attached = false;
        data_file = val;
      }
    }
  }
  if (compressed) return false;
  out.file = attached ? path : (fs::path(path).parent_path() / data_file).string();
  const double size = file_size(out.file);
  if (size < data_bytes) return false;
  // Attached data, or a header size / byte skip of -1, end the file; otherwise they start at the skip.
  out.offset = (attached || skip < 0) ? size - data_bytes : skip;
  return out.offset + data_bytes <= size;
}

}  // namespace

double available_memory_bytes() {
  double avail = 0;
  std::ifstream mi("/proc/meminfo");
  std::string key;
  double val;
  std::string unit;
  while (mi >> key >> val >> unit)
    if (key == "MemAvailable:") { avail = val * 1024.0; break; }
  for (const char* cg : {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::ifstream f(cg);
    std::string s;
    if (f >> s && s != "max") {
      double lim = std::atof(s.c_str());
      if (lim > 0 && lim < 1e18 && (avail == 0 || lim < avail)) avail = lim;
    }
  }
  return avail > 0 ? avail : 8.0 * 1073741824.0;
}

double peak_rss_bytes() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) * 1024.0;
  return 0;
}

VolumeInfo read_volume_info(const std::string& path) {
  if (!fs::exists(path) && path.find('%') == std::string::npos) throw InputError(path, "no such file or folder");
  const std::string e = extension(path);
  if (fs::is_directory(path) || is_tiff_ext(e)) return tiff_info(scan_tiff(path));
  if (e == ".nrrd" || e == ".nhdr" || e == ".mha" || e == ".mhd") {
    auto io = itk_io(path);
    return itk_info(io.GetPointer(), path);
  }
  throw InputError(path, "unknown volume format '" + e + "' (TIFF, NRRD, MHA/MHD expected)");
}

Volume read_volume(const std::string& path, const ReadVolumeOptions& opt) {
  if (!fs::exists(path) && path.find('%') == std::string::npos) throw InputError(path, "no such file or folder");
  const std::string e = extension(path);
  Volume v;
  v.source = path;
  const double bpv = opt.bytes_per_voxel_budget > 0 ? opt.bytes_per_voxel_budget : 4.0;
  auto set_range = [&](const VolumeInfo& info, int& zb, int& ze) {
    zb = std::max(0, opt.z_begin);
    ze = opt.z_end < 0 ? info.nz : std::min(info.nz, opt.z_end);
    if (ze <= zb) throw InputError(path, "empty z-range requested");
    v.nx = info.nx; v.ny = info.ny; v.nz = ze - zb; v.z0 = zb; v.nz_total = info.nz;
    v.spacing = info.spacing; v.unit = info.unit; v.spacing_known = info.spacing_known;
    v.bits = info.bits; v.is_float = info.is_float;
  };
  if (fs::is_directory(path) || is_tiff_ext(e)) {
    TiffSource s = scan_tiff(path);
    VolumeInfo info = tiff_info(s);
    int zb, ze;
    set_range(info, zb, ze);
    const double plane = double(s.page.w) * s.page.h;
    // Truncation / absurd sizes: uncompressed data must fit in the file(s).
    if (s.page.compression == COMPRESSION_NONE) {
      double total = 0;
      for (auto& f : s.files) total += file_size(f);
      if (plane * s.pages.size() * (s.page.bps / 8) > total + 1.0)
        throw InputError(s.files.front(), "truncated: header declares " + std::to_string(s.pages.size()) +
                                              " pages of " + std::to_string(s.page.w) + "x" + std::to_string(s.page.h) +
                                              " but the file is too short");
    }
    check_memory(path, plane * v.nz, bpv, opt.memory_limit);
    v.data.resize(v.size());
    read_tiff_pages(s, v, zb, ze);
  } else if (e == ".nrrd" || e == ".nhdr" || e == ".mha" || e == ".mhd") {
    auto io = itk_io(path);
    VolumeInfo info = itk_info(io.GetPointer(), path);
    int zb, ze;
    set_range(info, zb, ze);
    using C = itk::IOComponentEnum;
    const auto ct = io->GetComponentType();
    const std::size_t plane = std::size_t(info.nx) * info.ny;
    const std::size_t bytes = io->GetComponentSize();
    RawLayout raw_at;
    const bool slab_read = raw_layout(path, double(plane) * info.nz * bytes, raw_at);
    // Uncompressed data: only the pages [zb, ze) are read; otherwise ITK reads the whole volume.
    const double voxels = slab_read ? double(plane) * v.nz : double(plane) * info.nz;
    check_memory(path, voxels, bpv + bytes, opt.memory_limit);
    std::vector<unsigned char> raw;
    std::size_t off = std::size_t(zb) * plane;
    if (slab_read) {
      raw.resize(std::size_t(v.nz) * plane * bytes);
      std::FILE* f = std::fopen(raw_at.file.c_str(), "rb");
      if (!f) throw InputError(path, "cannot open the data file " + raw_at.file);
      const long long at = (long long)raw_at.offset + (long long)off * (long long)bytes;
      const bool ok = fseeko(f, off_t(at), SEEK_SET) == 0 && std::fread(raw.data(), 1, raw.size(), f) == raw.size();
      std::fclose(f);
      if (!ok) throw InputError(path, "truncated voxel data in " + raw_at.file);
      const uint16_t one = 1;
      const bool host_big = *reinterpret_cast<const unsigned char*>(&one) == 0;
      if (bytes > 1 && raw_at.big_endian != host_big)
        for (std::size_t q = 0; q < raw.size(); q += bytes) std::reverse(raw.begin() + q, raw.begin() + q + bytes);
      off = 0;
    } else {
      try {
        itk::ImageIORegion region(io->GetNumberOfDimensions());
        for (unsigned d = 0; d < io->GetNumberOfDimensions(); ++d) {
          region.SetIndex(d, 0);
          region.SetSize(d, io->GetDimensions(d));
        }
        io->SetIORegion(region);
        raw.resize(io->GetImageSizeInBytes());
        io->Read(raw.data());
      } catch (const itk::ExceptionObject& ex) {
        throw InputError(path, std::string("unreadable or truncated voxel data: ") + ex.GetDescription());
      }
    }
    v.data.resize(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::size_t j = off + i;
      float x = 0;
      switch (ct) {
        case C::UCHAR: x = raw[j]; break;
        case C::CHAR: x = reinterpret_cast<const int8_t*>(raw.data())[j]; break;
        case C::USHORT: x = reinterpret_cast<const uint16_t*>(raw.data())[j]; break;
        case C::SHORT: x = reinterpret_cast<const int16_t*>(raw.data())[j]; break;
        case C::UINT: x = float(reinterpret_cast<const uint32_t*>(raw.data())[j]); break;
        case C::INT: x = float(reinterpret_cast<const int32_t*>(raw.data())[j]); break;
        case C::FLOAT: x = reinterpret_cast<const float*>(raw.data())[j]; break;
        case C::DOUBLE: x = float(reinterpret_cast<const double*>(raw.data())[j]); break;
        default: break;
      }
      v.data[i] = x;
    }
  } else {
    throw InputError(path, "unknown volume format '" + e + "' (TIFF, NRRD, MHA/MHD expected)");
  }
  for (float x : v.data)
    if (!std::isfinite(x)) throw InputError(path, "volume contains NaN or infinite values");
  return v;
}

struct TiffStackWriter::Impl {
  AtomicOutput out;
  TIFF* t = nullptr;
  int nx = 0, ny = 0, nz = 0, bits = 8;
  std::array<double, 3> spacing{1, 1, 1};
  bool spacing_known = false;
  std::string desc;
  std::vector<unsigned char> line;
  explicit Impl(const std::string& path) : out(path) {}
};

TiffStackWriter::TiffStackWriter(const std::string& path, const Volume& v, int bits) {
  if (bits != 8 && bits != 16) throw UsageError("TIFF output supports 8 or 16 bits");
  if (v.nx <= 0 || v.ny <= 0 || v.nz <= 0) throw UsageError(path + ": empty volume");
  impl_ = new Impl(path);
  if (impl_->out.direct()) {  // libtiff seeks: a FIFO or /dev/stdout cannot hold a TIFF
    delete impl_;
    impl_ = nullptr;
    throw UsageError(path + ": TIFF output needs a regular file (not a device, FIFO or /dev/stdout)");
  }
  Impl& m = *impl_;
  m.nx = v.nx; m.ny = v.ny; m.nz = v.nz; m.bits = bits;
  m.spacing = v.spacing; m.spacing_known = v.spacing_known;
  install_tiff_handlers();
  m.t = TIFFOpen(m.out.temp_path().c_str(), v.size() * (bits / 8) > 3.9e9 ? "w8" : "w");
  if (!m.t) {
    delete impl_;
    impl_ = nullptr;
    throw Error(path + ": cannot create TIFF");
  }
  std::ostringstream desc;
  desc << "ImageJ=1.53t\nimages=" << v.nz << "\nslices=" << v.nz << "\n";
  if (v.spacing_known) desc << "unit=" << (v.unit == "um" ? "micron" : v.unit) << "\nspacing=" << v.spacing[2] << "\n";
  desc << "loop=false\n";
  m.desc = desc.str();
  m.line.resize(std::size_t(v.nx) * (bits / 8));
}

TiffStackWriter::~TiffStackWriter() {
  if (!impl_) return;
  if (impl_->t) TIFFClose(impl_->t);
  delete impl_;  // removes the temporary unless committed
}

void TiffStackWriter::write_page(const float* src_page) {
  Impl& m = *impl_;
  if (!m.t || k_ >= m.nz) throw Error(m.out.final_path() + ": more pages than declared");
  TIFF* t = m.t;
  const std::string& path = m.out.final_path();
  TIFFSetField(t, TIFFTAG_IMAGEWIDTH, uint32_t(m.nx));
  TIFFSetField(t, TIFFTAG_IMAGELENGTH, uint32_t(m.ny));
  TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, uint16_t(m.bits));
  TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, uint16_t(1));
  TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, uint16_t(SAMPLEFORMAT_UINT));
  TIFFSetField(t, TIFFTAG_PHOTOMETRIC, uint16_t(PHOTOMETRIC_MINISBLACK));
  TIFFSetField(t, TIFFTAG_PLANARCONFIG, uint16_t(PLANARCONFIG_CONTIG));
  TIFFSetField(t, TIFFTAG_COMPRESSION, uint16_t(COMPRESSION_NONE));
  TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, uint32_t(std::max(1, 65536 / std::max(1, int(m.line.size())))));
  if (m.spacing_known) {
    TIFFSetField(t, TIFFTAG_XRESOLUTION, float(1.0 / m.spacing[0]));
    TIFFSetField(t, TIFFTAG_YRESOLUTION, float(1.0 / m.spacing[1]));
    TIFFSetField(t, TIFFTAG_RESOLUTIONUNIT, uint16_t(RESUNIT_NONE));
  }
  if (k_ == 0) TIFFSetField(t, TIFFTAG_IMAGEDESCRIPTION, m.desc.c_str());
  const double maxv = m.bits == 8 ? 255.0 : 65535.0;
  for (int j = 0; j < m.ny; ++j) {
    const float* src = src_page + std::size_t(j) * m.nx;
    for (int i = 0; i < m.nx; ++i) {
      double x = std::round(std::clamp(double(src[i]), 0.0, maxv));
      if (m.bits == 8) m.line[i] = static_cast<unsigned char>(x);
      else reinterpret_cast<uint16_t*>(m.line.data())[i] = static_cast<uint16_t>(x);
    }
    if (TIFFWriteScanline(t, m.line.data(), uint32_t(j), 0) < 0) throw Error(path + ": write failed");
  }
  if (!TIFFWriteDirectory(t)) throw Error(path + ": write failed");
  ++k_;
}

void TiffStackWriter::commit() {
  Impl& m = *impl_;
  if (k_ != m.nz)
    throw Error(m.out.final_path() + ": " + std::to_string(k_) + " of " + std::to_string(m.nz) + " pages written");
  TIFFClose(m.t);
  m.t = nullptr;
  m.out.commit();
}

void write_tiff_stack(const std::string& path, const Volume& v, int bits) {
  TiffStackWriter w(path, v, bits);
  for (int k = 0; k < v.nz; ++k) w.write_page(v.data.data() + v.index(0, 0, k));
  w.commit();
}

}  // namespace gx::seg
