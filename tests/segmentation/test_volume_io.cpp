#include <gtest/gtest.h>

#include <tiffio.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "gx/errors.hpp"
#include "gx/seg/volume_io.hpp"

namespace fs = std::filesystem;

namespace {
std::string tmp(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("gx_seg_io_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return (d / name).string();
}
gx::seg::Volume ramp(int nx, int ny, int nz) {
  gx::seg::Volume v;
  v.nx = nx; v.ny = ny; v.nz = nz;
  v.data.resize(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) v.data[i] = float(i % 251);
  v.spacing = {0.0125, 0.0125, 0.0125};
  v.unit = "mm";
  v.spacing_known = true;
  return v;
}
}  // namespace

TEST(VolumeIo, TiffRoundTripKeepsValuesAndImageJSpacing) {
  auto v = ramp(17, 11, 5);
  const std::string p = tmp("ramp.tif");
  gx::seg::write_tiff_stack(p, v, 8);
  auto r = gx::seg::read_volume(p);
  ASSERT_EQ(r.nx, 17); ASSERT_EQ(r.ny, 11); ASSERT_EQ(r.nz, 5);
  EXPECT_EQ(r.data, v.data);
  EXPECT_TRUE(r.spacing_known);
  EXPECT_EQ(r.unit, "mm");
  EXPECT_NEAR(r.spacing[0], 0.0125, 1e-6);
  EXPECT_NEAR(r.spacing[2], 0.0125, 1e-9);
  // z-range read (slabs).
  gx::seg::ReadVolumeOptions o;
  o.z_begin = 2; o.z_end = 4;
  auto s = gx::seg::read_volume(p, o);
  EXPECT_EQ(s.nz, 2);
  EXPECT_EQ(s.z0, 2);
  EXPECT_EQ(s.at(3, 4, 0), v.at(3, 4, 2));
  // 16 bit.
  gx::seg::write_tiff_stack(tmp("ramp16.tif"), v, 16);
  EXPECT_EQ(gx::seg::read_volume(tmp("ramp16.tif")).data, v.data);
}

// The page-by-page writer: same file as write_tiff_stack; an incomplete stack never appears.
TEST(VolumeIo, TiffStackWriterStreamsPagesAtomically) {
  auto v = ramp(13, 7, 6);
  const std::string a = tmp("whole.tif"), b = tmp("paged.tif"), c = tmp("short.tif");
  gx::seg::write_tiff_stack(a, v, 16);
  {
    gx::seg::TiffStackWriter w(b, v, 16);
    for (int k = 0; k < v.nz; ++k) w.write_page(v.data.data() + v.index(0, 0, k));
    EXPECT_EQ(w.pages_written(), 6);
    w.commit();
  }
  std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
  std::string sa((std::istreambuf_iterator<char>(fa)), {}), sb((std::istreambuf_iterator<char>(fb)), {});
  EXPECT_FALSE(sa.empty());
  EXPECT_EQ(sa, sb);
  {
    gx::seg::TiffStackWriter w(c, v, 8);
    w.write_page(v.data.data());
    EXPECT_THROW(w.commit(), gx::Error);
  }
  EXPECT_FALSE(fs::exists(c));
  // A page more than declared is refused.
  {
    gx::seg::TiffStackWriter w(c, v, 8);
    for (int k = 0; k < v.nz; ++k) w.write_page(v.data.data() + v.index(0, 0, k));
    EXPECT_THROW(w.write_page(v.data.data()), gx::Error);
  }
  EXPECT_FALSE(fs::exists(c));
}

TEST(VolumeIo, RejectsBadTiffs) {
  // 2D: one page.
  auto v = ramp(8, 8, 1);
  gx::seg::write_tiff_stack(tmp("one.tif"), v, 8);
  EXPECT_THROW(gx::seg::read_volume(tmp("one.tif")), gx::InputError);
  // Truncated.
  auto w = ramp(64, 64, 8);
  gx::seg::write_tiff_stack(tmp("full.tif"), w, 8);
  fs::copy_file(tmp("full.tif"), tmp("trunc.tif"), fs::copy_options::overwrite_existing);
  fs::resize_file(tmp("trunc.tif"), fs::file_size(tmp("full.tif")) / 2);
  EXPECT_THROW(gx::seg::read_volume(tmp("trunc.tif")), gx::InputError);
  // Not a TIFF.
  { std::ofstream f(tmp("junk.tif")); f << "hello"; }
  EXPECT_THROW(gx::seg::read_volume(tmp("junk.tif")), gx::InputError);
  // RGB.
  TIFF* t = TIFFOpen(tmp("rgb.tif").c_str(), "w");
  for (int k = 0; k < 2; ++k) {
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, 4u); TIFFSetField(t, TIFFTAG_IMAGELENGTH, 4u);
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 8); TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 3);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_RGB); TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    unsigned char row[12] = {0};
    for (int y = 0; y < 4; ++y) TIFFWriteScanline(t, row, y, 0);
    TIFFWriteDirectory(t);
  }
  TIFFClose(t);
  EXPECT_THROW(gx::seg::read_volume(tmp("rgb.tif")), gx::InputError);
  EXPECT_THROW(gx::seg::read_volume(tmp("missing.tif")), gx::InputError);
}

TEST(VolumeIo, MetaImageAndAbsurdHeader) {
  // Valid MHA with spacing.
  {
    std::ofstream f(tmp("v.mha"), std::ios::binary);
    f << "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementSpacing = 0.02 0.02 0.02\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n";
    for (int i = 0; i < 24; ++i) f.put(char(i));
  }
  auto v = gx::seg::read_volume(tmp("v.mha"));
  EXPECT_EQ(v.nx, 4); EXPECT_EQ(v.nz, 2);
  EXPECT_EQ(v.at(3, 2, 1), 23.f);
  EXPECT_TRUE(v.spacing_known);
  EXPECT_NEAR(v.spacing[0], 0.02, 1e-12);
  // Absurd header: 1e15 voxels, 10 bytes of data. Must be refused before allocating.
  {
    std::ofstream f(tmp("huge.mha"), std::ios::binary);
    f << "ObjectType = Image\nNDims = 3\nDimSize = 100000 100000 100000\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n0123456789";
  }
  EXPECT_THROW(gx::seg::read_volume(tmp("huge.mha")), gx::InputError);
  // Truncated raw data.
  {
    std::ofstream f(tmp("short.mha"), std::ios::binary);
    f << "ObjectType = Image\nNDims = 3\nDimSize = 40 40 40\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n0123456789";
  }
  EXPECT_THROW(gx::seg::read_volume(tmp("short.mha")), gx::InputError);
  // 2D.
  {
    std::ofstream f(tmp("flat.mha"), std::ios::binary);
    f << "ObjectType = Image\nNDims = 2\nDimSize = 4 4\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n0123456789abcdef";
  }
  EXPECT_THROW(gx::seg::read_volume(tmp("flat.mha")), gx::InputError);
}

// Uncompressed NRRD / MetaImage z-ranges are read straight from the file (only those pages): the
// values must equal the same pages of a whole-volume read; big-endian 16-bit data are byte-swapped.
TEST(VolumeIo, RawZRangeReadsMatchWholeVolume) {
  const int nx = 5, ny = 4, nz = 6;
  auto value = [](int i, int j, int k) { return uint16_t(1000 * k + 37 * j + i + 300); };
  auto write_u16 = [&](std::ostream& f, bool big) {
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const uint16_t x = value(i, j, k);
          const char lo = char(x & 0xff), hi = char(x >> 8);
          if (big) { f.put(hi); f.put(lo); } else { f.put(lo); f.put(hi); }
        }
  };
  {
    std::ofstream f(tmp("z.nrrd"), std::ios::binary);
    f << "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 5 4 6\nspacings: 0.1 0.1 0.1\nendian: big\nencoding: raw\n\n";
    write_u16(f, true);
  }
  {
    std::ofstream f(tmp("z.mhd"));
    f << "ObjectType = Image\nNDims = 3\nDimSize = 5 4 6\nElementType = MET_USHORT\nBinaryDataByteOrderMSB = False\nElementDataFile = z.raw\n";
    std::ofstream r(tmp("z.raw"), std::ios::binary);
    write_u16(r, false);
  }
  {
    std::ofstream f(tmp("z.mha"), std::ios::binary);
    f << "ObjectType = Image\nNDims = 3\nDimSize = 5 4 6\nElementType = MET_USHORT\nElementDataFile = LOCAL\n";
    write_u16(f, false);
  }
  for (const char* name : {"z.nrrd", "z.mhd", "z.mha"}) {
    const auto whole = gx::seg::read_volume(tmp(name));
    gx::seg::ReadVolumeOptions o;
    o.z_begin = 2;
    o.z_end = 5;
    const auto part = gx::seg::read_volume(tmp(name), o);
    ASSERT_EQ(part.nz, 3) << name;
    EXPECT_EQ(part.z0, 2);
    EXPECT_EQ(part.nz_total, nz);
    for (int k = 0; k < part.nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          EXPECT_EQ(whole.at(i, j, k + 2), float(value(i, j, k + 2))) << name;
          EXPECT_EQ(part.at(i, j, k), float(value(i, j, k + 2))) << name;
        }
  }
}
