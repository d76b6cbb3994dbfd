// H5MD 1.1 file layer (profile: docs/formats.md), written with the HDF5 C API because its
// return-code error model lets every failure be turned into one typed, one-line exception.
#include "gx/h5md.hpp"

#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <set>
#include <sstream>
#include <tuple>
#include <stdexcept>
#include <utility>
#include <vector>

#include "gx/atomic_file.hpp"
#include "gx/errors.hpp"
#include "gx/h5_heap_check.hpp"
#include "gx/version.hpp"

namespace gx {
namespace {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3List must be contiguous doubles");

constexpr const char* kParticleGroup = "/particles/all";
constexpr const char* kStepPath = "/particles/all/position/step";
constexpr const char* kTimePath = "/particles/all/position/time";

// Names a field may not take: members of the particle group with a meaning of their own.
const std::set<std::string> kReservedParticleNames = {"position", "velocity", "force", "box",
                                                      "radius",   "id",       "flags", "image",
                                                      "species",  "mass",     "charge"};
// Observables that carry per-frame container data.
const std::set<std::string> kReservedObservables = {"lid_z", "box_lo", "box_hi"};

// Internal failure of an HDF5 call; converted at the API boundary into gx::Error (writing) or
// gx::InputError (reading).
struct H5Fail : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The innermost HDF5 error description (e.g. "truncated file: eof = ..."), for one-line messages.
// The system error of a failed write ("... error message = 'No space left on device', ...") is what
// a user can act on; newlines never reach the one-line message.
herr_t walk_cb(unsigned n, const H5E_error2_t* err, void* data) {
  if (n != 0 || !err->desc) return 0;
  std::string d = err->desc;
  const std::string key = "error message = '";
  if (auto i = d.find(key); i != std::string::npos) {
    const auto j = d.find('\'', i + key.size());
    d = d.substr(0, d.find(':')) + ": " + d.substr(i + key.size(), j == std::string::npos ? std::string::npos : j - i - key.size());
  }
  for (char& c : d)
    if (c == '\n' || c == '\r') c = ' ';
  *static_cast<std::string*>(data) = d;
  return 0;
}
std::string h5_detail() {
  std::string d;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, walk_cb, &d);  // innermost first
  return d;
}

void quiet_hdf5() {
  // No library shutdown at exit: after a failed close (a full disk) HDF5's exit handler closes the
  // file again and crashed in H5F__close_cb (exit 139). The OS reclaims everything at exit anyway;
  // it has to be said before the library's first call, and this is the first call of every API.
  static const bool once = (H5dont_atexit(), true);
  (void)once;
  // HDF5 prints its whole error stack to stderr by default; we report one line instead.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

hid_t ckid(hid_t id, const std::string& what) {
  if (id < 0) {
    std::string d = h5_detail();
    throw H5Fail(d.empty() ? what : what + " (" + d + ")");
  }
  return id;
}
void ckerr(herr_t r, const std::string& what) {
  if (r < 0) {
    std::string d = h5_detail();
    throw H5Fail(d.empty() ? what : what + " (" + d + ")");
  }
}

// Owns one HDF5 identifier.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer c) : id_(id), close_(c) {}
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = -1;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  herr_t release_checked() {  // close and report the result (files: pending writes happen here)
    herr_t r = 0;
    if (id_ >= 0 && close_) r = close_(id_);
    id_ = -1;
    return r;
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  operator hid_t() const { return id_; }

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

Handle group_create(hid_t loc, const std::string& name) {
  Handle lcpl(ckid(H5Pcreate(H5P_LINK_CREATE), "H5Pcreate"), H5Pclose);
  H5Pset_create_intermediate_group(lcpl, 1);
  return Handle(ckid(H5Gcreate2(loc, name.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT),
                     "cannot create group " + name),
                H5Gclose);
}
Handle group_open(hid_t loc, const std::string& name) {
  return Handle(ckid(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), "cannot open group " + name), H5Gclose);
}
Handle dataset_open(hid_t loc, const std::string& name) {
  return Handle(ckid(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "cannot open dataset " + name), H5Dclose);
}
Handle simple_space(const std::vector<hsize_t>& dims) {
  return Handle(ckid(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "H5Screate"),
                H5Sclose);
}
Handle vlen_string_type() {
  Handle t(ckid(H5Tcopy(H5T_C_S1), "H5Tcopy"), H5Tclose);
  ckerr(H5Tset_size(t, H5T_VARIABLE), "H5Tset_size");
  ckerr(H5Tset_cset(t, H5T_CSET_UTF8), "H5Tset_cset");
  return t;
}

// Does the path (relative to loc, components separated by '/') exist? Checks each component
// because H5Lexists fails on a missing intermediate group.
bool path_exists(hid_t loc, const std::string& path) {
  std::string cur;
  std::size_t pos = 0;
  if (!path.empty() && path[0] == '/') {
    cur = "/";
    pos = 1;
  }
  while (pos <= path.size()) {
    std::size_t next = path.find('/', pos);
    if (next == std::string::npos) next = path.size();
    std::string comp = path.substr(pos, next - pos);
    if (!comp.empty()) {
      cur += (cur.empty() || cur.back() == '/') ? comp : "/" + comp;
      htri_t e = H5Lexists(loc, cur.c_str(), H5P_DEFAULT);
      if (e <= 0) return false;
      // An intermediate component must be a group for the next H5Lexists to work.
      if (next < path.size()) {
        hid_t o = H5Oopen(loc, cur.c_str(), H5P_DEFAULT);
        if (o < 0) return false;
        bool is_group = H5Iget_type(o) == H5I_GROUP;
        H5Oclose(o);
        if (!is_group) return false;
      }
    }
    pos = next + 1;
  }
  return true;
}

H5I_type_t object_type(hid_t loc, const std::string& path) {
  if (!path_exists(loc, path)) return H5I_BADID;
  hid_t o = H5Oopen(loc, path.c_str(), H5P_DEFAULT);
  if (o < 0) return H5I_BADID;
  H5I_type_t t = H5Iget_type(o);
  H5Oclose(o);
  return t;
}
bool is_group(hid_t loc, const std::string& p) { return object_type(loc, p) == H5I_GROUP; }
bool is_dataset(hid_t loc, const std::string& p) { return object_type(loc, p) == H5I_DATASET; }

std::vector<std::string> member_names(hid_t loc, const std::string& group) {
  Handle g = group_open(loc, group);
  H5G_info_t info;
  ckerr(H5Gget_info(g, &info), "cannot list group " + group);
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    ssize_t n = H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (n < 0) ckerr(-1, "cannot list group " + group);
    std::string name(static_cast<std::size_t>(n), '\0');
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, &name[0], static_cast<std::size_t>(n) + 1,
                       H5P_DEFAULT);
    names.push_back(name);
  }
  return names;
}

// ---- attributes -------------------------------------------------------------------------------

void attr_delete_if_exists(hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) > 0) ckerr(H5Adelete(obj, name.c_str()), "cannot replace attribute " + name);
}
void attr_write(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
                const std::vector<hsize_t>& dims, const void* data) {
  attr_delete_if_exists(obj, name);
  Handle space = dims.empty() ? Handle(ckid(H5Screate(H5S_SCALAR), "H5Screate"), H5Sclose) : simple_space(dims);
  Handle a(ckid(H5Acreate2(obj, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT),
                "cannot create attribute " + name),
           H5Aclose);
  ckerr(H5Awrite(a, mem_type, data), "cannot write attribute " + name);
}
void attr_string(hid_t obj, const std::string& name, const std::string& value) {
  Handle t = vlen_string_type();
  const char* p = value.c_str();
  attr_write(obj, name, t, t, {}, &p);
}
void attr_strings(hid_t obj, const std::string& name, const std::vector<std::string>& values) {
  Handle t = vlen_string_type();
  std::vector<const char*> p;
  for (const auto& v : values) p.push_back(v.c_str());
  attr_write(obj, name, t, t, {values.size()}, p.data());
}
void attr_double(hid_t obj, const std::string& name, double v) {
  attr_write(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, &v);
}
void attr_doubles(hid_t obj, const std::string& name, const std::vector<double>& v) {
  attr_write(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {v.size()}, v.data());
}
void attr_int(hid_t obj, const std::string& name, int32_t v) {
  attr_write(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT32, {}, &v);
}
void attr_ints(hid_t obj, const std::string& name, const std::vector<int32_t>& v) {
  attr_write(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT32, {v.size()}, v.data());
}

bool attr_exists(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

std::string file_name(hid_t obj) {
  ssize_t n = H5Fget_name(obj, nullptr, 0);
  if (n <= 0) throw H5Fail("H5Fget_name");
  std::string s(static_cast<std::size_t>(n) + 1, '\0');
  H5Fget_name(obj, &s[0], s.size());
  s.resize(static_cast<std::size_t>(n));
  return s;
}

std::vector<std::string> attr_read_strings(hid_t obj, const std::string& name) {
  Handle a(ckid(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "cannot open attribute " + name), H5Aclose);
  Handle ft(ckid(H5Aget_type(a), "H5Aget_type"), H5Tclose);
  if (H5Tget_class(ft) != H5T_STRING) throw H5Fail("attribute " + name + " is not a string");
  Handle space(ckid(H5Aget_space(a), "H5Aget_space"), H5Sclose);
  hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n < 0) throw H5Fail("attribute " + name + ": bad dataspace");
  std::vector<std::string> out;
  if (H5Tis_variable_str(ft) > 0) {
    check_global_heaps(file_name(obj));  // libhdf5 1.10 trusts the heap's sizes (h5_heap_check.hpp)
    Handle mt(ckid(H5Tcopy(H5T_C_S1), "H5Tcopy"), H5Tclose);
    H5Tset_size(mt, H5T_VARIABLE);
    H5Tset_cset(mt, H5Tget_cset(ft));
    std::vector<char*> buf(static_cast<std::size_t>(n), nullptr);
    ckerr(H5Aread(a, mt, buf.data()), "cannot read attribute " + name);
    for (char* p : buf) out.emplace_back(p ? p : "");
    H5Dvlen_reclaim(mt, space, H5P_DEFAULT, buf.data());
  } else {
    // Read the bytes as stored (same padding), then cut at the first NUL.
    std::size_t size = H5Tget_size(ft);
    Handle mt(ckid(H5Tcopy(ft), "H5Tcopy"), H5Tclose);
    std::vector<char> buf(size * static_cast<std::size_t>(n) + 1, '\0');
    ckerr(H5Aread(a, mt, buf.data()), "cannot read attribute " + name);
    for (hssize_t i = 0; i < n; ++i) {
      const char* s = buf.data() + static_cast<std::size_t>(i) * size;
      out.emplace_back(s, strnlen(s, size));
    }
  }
  return out;
}
std::string attr_read_string(hid_t obj, const std::string& name) {
  auto v = attr_read_strings(obj, name);
  if (v.size() != 1) throw H5Fail("attribute " + name + " is not a single string");
  return v[0];
}
std::vector<double> attr_read_doubles(hid_t obj, const std::string& name) {
  Handle a(ckid(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "cannot open attribute " + name), H5Aclose);
  Handle ft(ckid(H5Aget_type(a), "H5Aget_type"), H5Tclose);
  H5T_class_t c = H5Tget_class(ft);
  if (c != H5T_FLOAT && c != H5T_INTEGER) throw H5Fail("attribute " + name + " is not numeric");
  Handle space(ckid(H5Aget_space(a), "H5Aget_space"), H5Sclose);
  hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<double> v(static_cast<std::size_t>(std::max<hssize_t>(n, 0)));
  ckerr(H5Aread(a, H5T_NATIVE_DOUBLE, v.data()), "cannot read attribute " + name);
  return v;
}
double attr_read_double(hid_t obj, const std::string& name) {
  auto v = attr_read_doubles(obj, name);
  if (v.size() != 1) throw H5Fail("attribute " + name + " is not a scalar");
  return v[0];
}

herr_t attr_name_cb(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}
std::vector<std::string> attr_names(hid_t obj) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  ckerr(H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &idx, attr_name_cb, &names), "cannot list attributes");
  return names;
}

// ---- datasets ---------------------------------------------------------------------------------

std::vector<hsize_t> dataset_dims(hid_t dset) {
  Handle space(ckid(H5Dget_space(dset), "H5Dget_space"), H5Sclose);
  int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) throw H5Fail("bad dataspace");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return dims;
}
H5T_class_t dataset_class(hid_t dset) {
  Handle t(ckid(H5Dget_type(dset), "H5Dget_type"), H5Tclose);
  return H5Tget_class(t);
}

void dataset_write_full(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type,
                        const std::vector<hsize_t>& dims, const void* data) {
  Handle space = simple_space(dims);
  Handle d(ckid(H5Dcreate2(loc, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                "cannot create dataset " + name),
           H5Dclose);
  bool empty = std::any_of(dims.begin(), dims.end(), [](hsize_t x) { return x == 0; });
  if (!empty) ckerr(H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "cannot write dataset " + name);
}

// Chunked dataset of shape [0, row...], unlimited along the first (time) axis. A chunk holds
// whole frames, about 4 KiB worth (at least one frame) and no more than `frames_hint` frames, so
// that short files waste little space and per-frame appends touch one chunk per dataset.
Handle dataset_create_extendible(hid_t loc, const std::string& name, hid_t file_type,
                                 const std::vector<hsize_t>& row, std::size_t frames_hint) {
  std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{1};
  std::size_t row_bytes = H5Tget_size(file_type);
  for (hsize_t r : row) {
    dims.push_back(r);
    maxdims.push_back(r);
    chunk.push_back(std::max<hsize_t>(r, 1));
    row_bytes *= std::max<hsize_t>(r, 1);
  }
  chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(frames_hint, 4096 / std::max<std::size_t>(row_bytes, 1)));
  Handle space(ckid(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()), "H5Screate"),
               H5Sclose);
  Handle dcpl(ckid(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate"), H5Pclose);
  ckerr(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), "H5Pset_chunk " + name);
  return Handle(ckid(H5Dcreate2(loc, name.c_str(), file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                     "cannot create dataset " + name),
                H5Dclose);
}

void dataset_resize_rows(hid_t dset, hsize_t rows, const std::string& name) {
  std::vector<hsize_t> dims = dataset_dims(dset);
  if (dims.empty()) throw H5Fail(name + " is a scalar");
  dims[0] = rows;
  ckerr(H5Dset_extent(dset, dims.data()), "cannot resize " + name);
}

// Appends row `t` (extends the dataset to t+1 rows first).
void dataset_write_row(hid_t dset, hsize_t t, hid_t mem_type, const void* data, const std::string& name) {
  dataset_resize_rows(dset, t + 1, name);
  std::vector<hsize_t> dims = dataset_dims(dset);
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = t;
  count[0] = 1;
  bool empty = std::any_of(count.begin(), count.end(), [](hsize_t x) { return x == 0; });
  if (empty) return;
  Handle fspace(ckid(H5Dget_space(dset), "H5Dget_space"), H5Sclose);
  ckerr(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr), "select");
  Handle mspace = simple_space(count);
  ckerr(H5Dwrite(dset, mem_type, mspace, fspace, H5P_DEFAULT, data), "cannot write " + name);
}

// An unfiltered dataset whose stored bytes are fewer than its shape needs is damaged: libhdf5 1.10
// then copies past its chunk buffer (found by tests/fuzz/fuzz_h5: a chunk of 308 bytes for 312)
// and returns whatever lies beyond. Refused before the read.
// Any chunked dataset: libhdf5 allocates one whole chunk to read from it (found by fuzz_h5: a chunk
// shape mutated to 2 GB), so chunks are bounded first (granxtal writes one frame per chunk; 1 GiB is
// 4e7 particles' positions).
constexpr hsize_t kMaxChunkBytes = hsize_t(1) << 30;

void check_stored_size(hid_t dset, const std::vector<hsize_t>& dims, const std::string& name) {
  Handle dcpl(H5Dget_create_plist(dset), H5Pclose);
  Handle type(H5Dget_type(dset), H5Tclose);
  if (!dcpl.valid() || !type.valid()) return;
  if (H5Pget_layout(dcpl) == H5D_CHUNKED) {
    std::vector<hsize_t> chunk(H5S_MAX_RANK);
    const int rank = H5Pget_chunk(dcpl, H5S_MAX_RANK, chunk.data());
    long double bytes = static_cast<long double>(H5Tget_size(type));
    for (int i = 0; i < rank; ++i) bytes *= static_cast<long double>(chunk[i]);
    if (rank < 0 || bytes > static_cast<long double>(kMaxChunkBytes))
      throw H5Fail(name + ": chunks of " + std::to_string(static_cast<double>(bytes)) +
                   " bytes (more than 1 GiB: damaged file)");
  }
  // Stored bytes come from the chunk index, which libhdf5 trusts when it allocates the chunk it
  // reads (fuzz_h5: one 8-byte chunk recorded as 2 GB); no dataset stores more than its file holds.
  const hsize_t stored = H5Dget_storage_size(dset);
  {
    Handle file(H5Iget_file_id(dset), H5Fclose);
    hsize_t file_size = 0;
    if (file.valid() && H5Fget_filesize(file, &file_size) >= 0 && stored > file_size)
      throw H5Fail(name + ": " + std::to_string(stored) + " bytes stored in a file of " + std::to_string(file_size) +
                   " (damaged file)");
  }
  if (H5Pget_nfilters(dcpl) != 0 || H5Tis_variable_str(type) > 0) return;
  const hsize_t elem = H5Tget_size(type);
  hsize_t need = elem;
  for (hsize_t d : dims) need *= d;
  if (H5Pget_layout(dcpl) == H5D_CHUNKED) {
    // Chunks not written yet (a kill during an append) are legitimate; a chunk shorter than its
    // shape is not: unfiltered chunks all hold chunk-size bytes.
    std::vector<hsize_t> chunk(dims.size() ? dims.size() : 1);
    const int rank = H5Pget_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
    hsize_t chunk_bytes = elem;
    for (int i = 0; i < rank; ++i) chunk_bytes *= chunk[i];
    if (rank > 0 && chunk_bytes > 0 && stored % chunk_bytes != 0)
      throw H5Fail(name + ": " + std::to_string(stored) + " bytes stored, not a whole number of " +
                   std::to_string(chunk_bytes) + "-byte chunks (damaged file)");
  } else if (stored != 0 && stored < need) {
    throw H5Fail(name + ": " + std::to_string(stored) + " bytes stored for a shape that needs " + std::to_string(need) +
                 " (damaged file)");
  }
}

// Reads rows [t0, t1) (all of a dataset when it has no time axis: pass t0 = t1 = SIZE_MAX).
template <class T>
std::vector<T> dataset_read(hid_t dset, hid_t mem_type, const std::string& name, std::size_t t0 = SIZE_MAX,
                            std::size_t t1 = SIZE_MAX) {
  std::vector<hsize_t> dims = dataset_dims(dset);
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  if (t0 != SIZE_MAX) {
    if (dims.empty() || t1 > dims[0] || t0 > t1) throw H5Fail("row range outside " + name);
    start[0] = t0;
    count[0] = t1 - t0;
  }
  std::size_t total = 1;
  for (hsize_t c : count) total *= static_cast<std::size_t>(c);
  std::vector<T> out(total);
  if (total == 0) return out;
  check_stored_size(dset, dims, name);
  Handle fspace(ckid(H5Dget_space(dset), "H5Dget_space"), H5Sclose);
  if (!dims.empty())
    ckerr(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr), "select");
  Handle mspace = dims.empty() ? Handle(ckid(H5Screate(H5S_SCALAR), "H5Screate"), H5Sclose) : simple_space(count);
  ckerr(H5Dread(dset, mem_type, mspace, fspace, H5P_DEFAULT, out.data()), "cannot read " + name);
  return out;
}

std::string join_dims(const std::vector<hsize_t>& d) {
  std::ostringstream s;
  s << '[';
  for (std::size_t i = 0; i < d.size(); ++i) s << (i ? "," : "") << d[i];
  s << ']';
  return s.str();
}

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

bool same_double(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

std::string kind_name(Container::Kind k) {
  switch (k) {
    case Container::Kind::cylinder: return "cylinder";
    case Container::Kind::box: return "box";
    default: return "none";
  }
}

// Length units a reader accepts (H5MD unit strings), in metres.
bool length_factor(const std::string& u, double* f) {
  static const std::map<std::string, double> table = {
      {"m", 1.0},    {"cm", 1e-2},    {"mm", 1e-3},    {"um", 1e-6},     {"nm", 1e-9},
      {"pm", 1e-12}, {"fm", 1e-15},   {"A", 1e-10},    {"Angstrom", 1e-10}, {"angstrom", 1e-10}};
  auto it = table.find(u);
  if (it == table.end()) return false;
  *f = it->second;
  return true;
}
bool time_factor(const std::string& u, double* f) {
  static const std::map<std::string, double> table = {
      {"s", 1.0}, {"ms", 1e-3}, {"us", 1e-6}, {"ns", 1e-9}, {"ps", 1e-12}, {"fs", 1e-15}};
  auto it = table.find(u);
  if (it == table.end()) return false;
  *f = it->second;
  return true;
}
// "L T-1" (H5MD notation, e.g. "m s-1", "Angstrom ps-1") or "L/T".
bool velocity_factor(const std::string& u, double* f) {
  std::string l, t;
  auto sp = u.find(' ');
  if (sp != std::string::npos && u.size() > sp + 3 && u.compare(u.size() - 2, 2, "-1") == 0) {
    l = u.substr(0, sp);
    t = u.substr(sp + 1, u.size() - sp - 3);
  } else if ((sp = u.find('/')) != std::string::npos) {
    l = u.substr(0, sp);
    t = u.substr(sp + 1);
  } else {
    return false;
  }
  double fl, ft;
  if (!length_factor(l, &fl) || !time_factor(t, &ft)) return false;
  *f = fl / ft;
  return true;
}

void check_name(const std::string& name, const std::string& what) {
  if (name.empty() || name == "." || name.find('/') != std::string::npos)
    throw Error("cannot write H5MD: invalid " + what + " name '" + name + "'");
}

// ---- the reader -------------------------------------------------------------------------------

// A per-particle quantity: a time-independent dataset [N] or a time-dependent element value [T][N].
struct PerParticle {
  std::string path;  // dataset path
  bool time_dependent = false;
};

class Reader {
 public:
  // default_radius (m, > 0): the radius of every particle when the file has no radius dataset.
  explicit Reader(const std::string& path, double default_radius = 0.0) : path_(path), default_radius_(default_radius) {
    quiet_hdf5();
    struct stat st;
    if (::stat(path.c_str(), &st) != 0) bad(std::string("cannot open: ") + std::strerror(errno));
    if (S_ISDIR(st.st_mode)) bad("is a directory, not an HDF5 file");
    if (::access(path.c_str(), R_OK) != 0) bad(std::string("cannot read: ") + std::strerror(errno));
    htri_t is = H5Fis_hdf5(path.c_str());
    if (is <= 0) bad("not an HDF5 file");
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
#if H5_VERSION_GE(1, 10, 7)
    if (f < 0) {
      // A file that another process (a running demsim) holds open for writing is locked by
      // HDF5; read it without the lock: the writer flushes after every frame, so whole frames
      // are seen. (Not the first choice: in one process both opens must use the same flag.)
      std::string first = h5_detail();
      Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
      H5Pset_file_locking(fapl, 0, 1);
      f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl);
      if (f < 0) bad("truncated or damaged HDF5 file (" + first + ")");
    }
#endif
    if (f < 0) bad("truncated or damaged HDF5 file (" + h5_detail() + ")");
    file_ = Handle(f, H5Fclose);
    try {
      scan();
    } catch (const H5Fail& e) {
      bad(e.what());
    }
  }

  std::size_t frames() const { return frames_; }
  std::size_t particles() const { return n_; }
  const std::string& path() const { return path_; }
  bool has_velocity() const { return !velocity_.empty(); }
  bool has_flags() const { return !flags_.path.empty(); }
  const std::vector<std::string>& field_names() const { return field_names_; }
  const std::vector<std::string>& int_field_names() const { return int_field_names_; }
  const std::vector<std::string>& observable_names() const { return observable_names_; }
  const Container& container0() const { return container_; }
  // Every time-dependent dataset (value, step and time of every element read), for resizing.
  const std::vector<std::string>& time_datasets() const { return time_datasets_; }

  std::map<std::string, std::string> parameters() const {
    std::map<std::string, std::string> out;
    if (!is_group(file_, "/parameters/run")) return out;
    try {
      Handle g = group_open(file_, "/parameters/run");
      for (const auto& name : attr_names(g)) out[name] = attr_read_string(g, name);
    } catch (const H5Fail& e) {
      bad(std::string("/parameters/run: ") + e.what());
    }
    return out;
  }

  std::vector<Packing> read(std::size_t t0, std::size_t t1) const {
    std::vector<Packing> out(t1 - t0);
    std::size_t nf = t1 - t0;
    try {
      // Positions.
      auto pos = rows<double>(pos_path_ + "/value", H5T_NATIVE_DOUBLE, t0, t1);
      auto vel = velocity_.empty() ? std::vector<double>() : rows<double>(velocity_ + "/value", H5T_NATIVE_DOUBLE, t0, t1);
      auto step = rows<int64_t>(pos_path_ + "/step", H5T_NATIVE_INT64, t0, t1);
      std::vector<double> time(nf, 0.0);
      if (has_time_) time = rows<double>(pos_path_ + "/time", H5T_NATIVE_DOUBLE, t0, t1);
      auto radius = radius_.path.empty() ? std::vector<double>(n_, default_radius_)
                                         : per_particle<double>(radius_, H5T_NATIVE_DOUBLE, t0, t1);
      std::vector<int64_t> id;
      if (!id_.path.empty()) id = per_particle<int64_t>(id_, H5T_NATIVE_INT64, t0, t1);
      std::vector<uint32_t> flags;
      if (!flags_.path.empty()) flags = per_particle<uint32_t>(flags_, H5T_NATIVE_UINT32, t0, t1);
      std::vector<std::vector<double>> fields;
      for (const auto& f : field_names_)
        fields.push_back(rows<double>(group_ + "/" + f + "/value", H5T_NATIVE_DOUBLE, t0, t1));
      std::vector<std::vector<int32_t>> ifields;
      for (const auto& f : int_field_names_)
        ifields.push_back(rows<int32_t>(group_ + "/" + f + "/value", H5T_NATIVE_INT32, t0, t1));
      std::vector<std::vector<double>> obs;
      for (const auto& o : observable_names_)
        obs.push_back(rows<double>("/observables/" + o + "/value", H5T_NATIVE_DOUBLE, t0, t1));
      std::vector<double> lid, blo, bhi, edges;
      if (has_lid_) lid = rows<double>("/observables/lid_z/value", H5T_NATIVE_DOUBLE, t0, t1);
      if (has_box_lo_) blo = rows<double>("/observables/box_lo/value", H5T_NATIVE_DOUBLE, t0, t1);
      if (has_box_hi_) bhi = rows<double>("/observables/box_hi/value", H5T_NATIVE_DOUBLE, t0, t1);
      if (!edges_path_.empty()) {
        Handle d = dataset_open(file_, edges_path_);
        edges = edges_time_dependent_ ? dataset_read<double>(d, H5T_NATIVE_DOUBLE, edges_path_, t0, t1)
                                      : dataset_read<double>(d, H5T_NATIVE_DOUBLE, edges_path_);
      }
      const std::size_t n = n_;
      const std::size_t esz = edges_matrix_ ? 9 : 3;
      for (std::size_t k = 0; k < nf; ++k) {
        Packing& p = out[k];
        const std::size_t frame = t0 + k;
        p.position = to_vec3(pos, k * n * 3, n);
        scale(p.position, pos_factor_);
        if (!vel.empty()) {
          p.velocity = to_vec3(vel, k * n * 3, n);
          scale(p.velocity, vel_factor_);
        }
        p.radius.assign(radius.begin() + (radius_.time_dependent ? k * n : 0),
                        radius.begin() + (radius_.time_dependent ? k * n : 0) + n);
        if (radius_factor_ != 1.0 && !radius_.path.empty())
          for (double& r : p.radius) r *= radius_factor_;
        if (id.empty()) {
          p.id.resize(n);
          for (std::size_t i = 0; i < n; ++i) p.id[i] = static_cast<int64_t>(i);
        } else {
          p.id.assign(id.begin() + (id_.time_dependent ? k * n : 0), id.begin() + (id_.time_dependent ? k * n : 0) + n);
        }
        if (!flags.empty())
          p.flags.assign(flags.begin() + (flags_.time_dependent ? k * n : 0),
                         flags.begin() + (flags_.time_dependent ? k * n : 0) + n);
        p.step = step[k];
        p.time = time[k] * time_factor_;
        for (std::size_t j = 0; j < field_names_.size(); ++j)
          p.fields[field_names_[j]].assign(fields[j].begin() + k * n, fields[j].begin() + (k + 1) * n);
        for (std::size_t j = 0; j < int_field_names_.size(); ++j)
          p.int_fields[int_field_names_[j]].assign(ifields[j].begin() + k * n, ifields[j].begin() + (k + 1) * n);
        for (std::size_t j = 0; j < observable_names_.size(); ++j) p.observables[observable_names_[j]] = obs[j][k];
        p.container = container_;
        if (has_lid_) p.container.cylinder.lid_z = lid[k] * lid_factor_;
        if (!edges.empty()) {
          const double* e = edges.data() + (edges_time_dependent_ ? k * esz : 0);
          Vec3 ed = edges_matrix_ ? Vec3(e[0], e[4], e[8]) : Vec3(e[0], e[1], e[2]);
          p.container.box.hi = p.container.box.lo + ed * edges_factor_;
        }
        if (has_box_lo_) p.container.box.lo = Vec3(blo[3 * k], blo[3 * k + 1], blo[3 * k + 2]) * box_lo_factor_;
        if (has_box_hi_) p.container.box.hi = Vec3(bhi[3 * k], bhi[3 * k + 1], bhi[3 * k + 2]) * box_hi_factor_;
        p.length_unit = length_unit_;
        p.provenance = provenance_;
        p.units = units_;
        validate(p, frame);
      }
    } catch (const H5Fail& e) {
      bad(e.what());
    }
    return out;
  }

  [[noreturn]] void bad(const std::string& problem) const { throw InputError(path_, problem); }

 private:
  template <class T>
  std::vector<T> rows(const std::string& dpath, hid_t mem_type, std::size_t t0, std::size_t t1) const {
    Handle d = dataset_open(file_, dpath);
    return dataset_read<T>(d, mem_type, dpath, t0, t1);
  }
  template <class T>
  std::vector<T> per_particle(const PerParticle& q, hid_t mem_type, std::size_t t0, std::size_t t1) const {
    Handle d = dataset_open(file_, q.path);
    return q.time_dependent ? dataset_read<T>(d, mem_type, q.path, t0, t1) : dataset_read<T>(d, mem_type, q.path);
  }
  static Vec3List to_vec3(const std::vector<double>& a, std::size_t offset, std::size_t n) {
    Vec3List v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = Vec3(a[offset + 3 * i], a[offset + 3 * i + 1], a[offset + 3 * i + 2]);
    return v;
  }
  static void scale(Vec3List& v, double f) {
    if (f == 1.0) return;  // keep our own files bit-exact
    for (auto& x : v) x *= f;
  }

  void validate(const Packing& p, std::size_t frame) const {
    const std::string fr = " at frame " + std::to_string(frame);
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!p.position[i].allFinite())
        bad(pos_path_ + "/value: non-finite position" + fr + ", particle " + std::to_string(i) + " (id " +
            std::to_string(p.id[i]) + ")");
      if (!p.velocity.empty() && !p.velocity[i].allFinite())
        bad(velocity_ + "/value: non-finite velocity" + fr + ", particle " + std::to_string(i) + " (id " +
            std::to_string(p.id[i]) + ")");
      if (!(p.radius[i] > 0.0) || !std::isfinite(p.radius[i]))
        bad(radius_.path + ": radius " + num(p.radius[i]) + " is not positive and finite" + fr +
            ", particle " + std::to_string(i) + " (id " + std::to_string(p.id[i]) + ")");
    }
    // No two particles at the same point (exactly equal centres: a duplicated record).
    std::vector<std::size_t> order(p.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    auto less = [&](std::size_t a, std::size_t b) {
      const Vec3 &u = p.position[a], &w = p.position[b];
      return std::tie(u.x(), u.y(), u.z(), a) < std::tie(w.x(), w.y(), w.z(), b);  // index: deterministic message
    };
    std::sort(order.begin(), order.end(), less);
    for (std::size_t i = 1; i < order.size(); ++i)
      if (p.position[order[i]] == p.position[order[i - 1]])
        bad(pos_path_ + "/value: particles " + std::to_string(p.id[order[i - 1]]) + " and " +
            std::to_string(p.id[order[i]]) + " have the same centre" + fr);
    if (id_.time_dependent) {  // a time-independent list is checked once, in scan()
      std::vector<int64_t> s = p.id;
      std::sort(s.begin(), s.end());
      auto it = std::adjacent_find(s.begin(), s.end());
      if (it != s.end()) bad(id_.path + ": duplicate particle id " + std::to_string(*it));
    }
  }

  void note_length(const std::string& dpath, hsize_t len) { lengths_.emplace_back(dpath, len); }

  // Opens a time-dependent element `epath` (a group with value/step[/time]); checks the value rank
  // and, from the second dimension on, the shape `row`; records the lengths.
  void element(const std::string& epath, const std::vector<hsize_t>& row, bool float_only, bool* has_time = nullptr) {
    const std::string v = epath + "/value", s = epath + "/step", t = epath + "/time";
    if (!is_dataset(file_, v)) bad("missing dataset " + v);
    Handle d = dataset_open(file_, v);
    auto dims = dataset_dims(d);
    std::vector<hsize_t> want{0};
    want.insert(want.end(), row.begin(), row.end());
    bool ok = dims.size() == want.size();
    for (std::size_t i = 1; ok && i < dims.size(); ++i) ok = dims[i] == want[i];
    if (!ok) {
      std::string w = "[T";
      for (hsize_t r : row) w += "," + std::to_string(r);
      w += "]";
      bad(v + ": shape " + join_dims(dims) + ", expected " + w);
    }
    H5T_class_t c = dataset_class(d);
    if (!(c == H5T_FLOAT || (!float_only && c == H5T_INTEGER))) bad(v + ": not a numeric dataset");
    note_length(v, dims[0]);
    if (!is_dataset(file_, s)) bad("missing dataset " + s);
    {
      Handle sd = dataset_open(file_, s);
      auto sdims = dataset_dims(sd);
      if (sdims.size() != 1) bad(s + ": expected a one-dimensional step dataset, shape " + join_dims(sdims));
      if (dataset_class(sd) != H5T_INTEGER) bad(s + ": not an integer dataset");
      note_length(s, sdims[0]);
      step_paths_.push_back(s);
    }
    bool ht = is_dataset(file_, t);
    if (ht) {
      Handle td = dataset_open(file_, t);
      auto tdims = dataset_dims(td);
      if (tdims.size() != 1) bad(t + ": expected a one-dimensional time dataset, shape " + join_dims(tdims));
      note_length(t, tdims[0]);
      time_datasets_.push_back(t);
    }
    if (has_time) *has_time = ht;
    time_datasets_.push_back(v);
    time_datasets_.push_back(s);
  }

  PerParticle per_particle_member(const std::string& name, bool required, bool float_only) {
    const std::string p = group_ + "/" + name;
    PerParticle q;
    if (is_dataset(file_, p)) {
      Handle d = dataset_open(file_, p);
      auto dims = dataset_dims(d);
      if (dims.size() != 1 || dims[0] != n_)
        bad(p + ": shape " + join_dims(dims) + ", expected [" + std::to_string(n_) + "] (one per particle)");
      H5T_class_t c = dataset_class(d);
      if (!(c == H5T_FLOAT || (!float_only && c == H5T_INTEGER))) bad(p + ": not a numeric dataset");
      q.path = p;
    } else if (is_group(file_, p)) {
      element(p, {n_}, float_only);
      q.path = p + "/value";
      q.time_dependent = true;
    } else if (required) {
      bad("missing dataset " + p);
    }
    return q;
  }

  // Before anything is allocated from a dataset's shape: an uncompressed dataset cannot hold more
  // than the file, and nothing may need more than half of this machine's memory (a 2 KB file
  // declaring 2e9 particles allocated 48 GB before).
  void check_fits(hid_t d, const std::string& name, const std::vector<hsize_t>& dims) {
    long double bytes = 8;
    for (hsize_t x : dims) bytes *= static_cast<long double>(x);
    struct stat st;
    const long double file_bytes = ::stat(path_.c_str(), &st) == 0 ? static_cast<long double>(st.st_size) : 0;
    Handle dcpl(H5Dget_create_plist(d), H5Pclose);
    const bool filtered = dcpl.valid() && H5Pget_nfilters(dcpl) > 0;
    const long double mem = static_cast<long double>(::sysconf(_SC_PHYS_PAGES)) * ::sysconf(_SC_PAGE_SIZE);
    auto gib = [](long double b) { return std::to_string(static_cast<double>(b / (1024.0L * 1024 * 1024))) + " GiB"; };
    if (!filtered && bytes > file_bytes)
      bad(name + ": shape " + join_dims(dims) + " needs " + gib(bytes) + ", more than the file holds (" +
          std::to_string(static_cast<long long>(file_bytes)) + " bytes)");
    if (mem > 0 && bytes > mem / 2)
      bad(name + ": shape " + join_dims(dims) + " needs " + gib(bytes) + ", more than half of this machine's memory");
  }

  std::string unit_of(const std::string& dpath) {
    Handle d = dataset_open(file_, dpath);
    return attr_exists(d, "unit") ? attr_read_string(d, "unit") : std::string();
  }
  double length_unit_factor(const std::string& dpath) {
    std::string u = unit_of(dpath);
    if (u.empty()) return 1.0;  // dimensionless data are taken as metres (see packing.hpp)
    double f;
    if (!length_factor(u, &f)) bad(dpath + ": unsupported length unit '" + u + "'");
    return f;
  }

  void scan() {
    if (!is_group(file_, "/h5md")) bad("not an H5MD file: missing group /h5md");
    {
      Handle h = group_open(file_, "/h5md");
      if (!attr_exists(h, "version")) bad("/h5md: missing attribute version");
      auto v = attr_read_doubles(h, "version");
      if (v.size() != 2 || v[0] != 1.0) bad("/h5md: unsupported H5MD version");
    }
    if (is_group(file_, kParticleGroup)) {
      group_ = kParticleGroup;
    } else if (is_group(file_, "/particles")) {
      auto names = member_names(file_, "/particles");
      if (names.size() != 1 || !is_group(file_, "/particles/" + names[0]))
        bad("missing group /particles/all (and no single other particle group)");
      group_ = "/particles/" + names[0];
    } else {
      bad("missing group /particles");
    }
    const std::string box = group_ + "/box";
    if (!is_group(file_, box)) bad("missing group " + box);
    std::array<bool, 3> periodic{false, false, false};
    {
      Handle b = group_open(file_, box);
      if (!attr_exists(b, "dimension")) bad(box + ": missing attribute dimension");
      if (attr_read_double(b, "dimension") != 3.0) bad(box + ": dimension is not 3");
      if (attr_exists(b, "boundary")) {
        auto bnd = attr_read_strings(b, "boundary");
        if (bnd.size() != 3) bad(box + ": boundary must hold 3 strings");
        for (int i = 0; i < 3; ++i) {
          if (bnd[i] != "periodic" && bnd[i] != "none") bad(box + ": boundary '" + bnd[i] + "' is neither periodic nor none");
          periodic[i] = bnd[i] == "periodic";
        }
      }
    }

    // Positions define N.
    pos_path_ = group_ + "/position";
    if (!is_group(file_, pos_path_)) bad("missing group " + pos_path_);
    {
      const std::string v = pos_path_ + "/value";
      if (!is_dataset(file_, v)) bad("missing dataset " + v);
      Handle d = dataset_open(file_, v);
      auto dims = dataset_dims(d);
      if (dims.size() != 3 || dims[2] != 3) bad(v + ": shape " + join_dims(dims) + ", expected [T,N,3]");
      n_ = dims[1];
      if (n_ == 0) bad(v + ": holds no particles (N = 0)");
      check_fits(d, v, dims);
    }
    element(pos_path_, {n_, 3}, true, &has_time_);
    pos_factor_ = length_unit_factor(pos_path_ + "/value");
    if (has_time_) {
      std::string u = unit_of(pos_path_ + "/time");
      if (!u.empty() && !time_factor(u, &time_factor_)) bad(pos_path_ + "/time: unsupported time unit '" + u + "'");
    }
    if (is_group(file_, group_ + "/velocity")) {
      velocity_ = group_ + "/velocity";
      element(velocity_, {n_, 3}, true);
      std::string u = unit_of(velocity_ + "/value");
      if (!u.empty() && !velocity_factor(u, &vel_factor_))
        bad(velocity_ + "/value: unsupported velocity unit '" + u + "'");
    }
    radius_ = per_particle_member("radius", false, true);
    if (radius_.path.empty() && !(default_radius_ > 0))
      bad("missing dataset " + group_ + "/radius (a file without radii needs a radius given, e.g. --radius R)");
    if (!radius_.path.empty()) {
      std::string u = unit_of(radius_.path);
      if (!u.empty() && !length_factor(u, &radius_factor_)) bad(radius_.path + ": unsupported length unit '" + u + "'");
      if (u.empty()) radius_factor_ = pos_factor_;
    }
    id_ = per_particle_member("id", false, false);
    flags_ = per_particle_member("flags", false, false);

    // Further time-dependent [T][N] elements are per-particle fields.
    for (const auto& name : member_names(file_, group_)) {
      if (kReservedParticleNames.count(name)) continue;
      const std::string p = group_ + "/" + name;
      if (!is_group(file_, p) || !is_dataset(file_, p + "/value")) continue;
      Handle d = dataset_open(file_, p + "/value");
      auto dims = dataset_dims(d);
      if (dims.size() != 2) continue;  // not a per-particle scalar: ignored (docs/formats.md)
      if (dims[1] != n_)
        bad(p + "/value: " + std::to_string(dims[1]) + " particles per frame, but position has " + std::to_string(n_));
      H5T_class_t c = dataset_class(d);
      element(p, {n_}, false);
      (c == H5T_INTEGER ? int_field_names_ : field_names_).push_back(name);
      if (std::string u = unit_of(p + "/value"); !u.empty()) units_[name] = u;
    }

    if (is_group(file_, "/observables")) {
      for (const auto& name : member_names(file_, "/observables")) {
        const std::string p = "/observables/" + name;
        if (!is_group(file_, p) || !is_dataset(file_, p + "/value")) continue;
        Handle d = dataset_open(file_, p + "/value");
        auto dims = dataset_dims(d);
        if (name == "box_lo" || name == "box_hi") {
          element(p, {3}, true);
          (name == "box_lo" ? box_lo_factor_ : box_hi_factor_) = length_unit_factor(p + "/value");
          (name == "box_lo" ? has_box_lo_ : has_box_hi_) = true;
        } else if (dims.size() == 1) {
          element(p, {}, false);
          if (name == "lid_z") {
            lid_factor_ = length_unit_factor(p + "/value");
            has_lid_ = true;
          } else {
            observable_names_.push_back(name);
            if (std::string u = unit_of(p + "/value"); !u.empty()) units_[name] = u;
          }
        }  // other shapes: ignored (docs/formats.md)
      }
    }

    // Box edges (used when the file has no /parameters/container, i.e. it was not written by us).
    const std::string edges = box + "/edges";
    if (is_group(file_, edges)) {
      Handle d = dataset_open(file_, edges + "/value");
      auto dims = dataset_dims(d);
      if (dims.size() == 3 && dims[1] == 3 && dims[2] == 3) {
        edges_matrix_ = true;
        element(edges, {3, 3}, true);
      } else {
        element(edges, {3}, true);
      }
      edges_path_ = edges + "/value";
      edges_time_dependent_ = true;
    } else if (is_dataset(file_, edges)) {
      Handle d = dataset_open(file_, edges);
      auto dims = dataset_dims(d);
      if (dims == std::vector<hsize_t>{3, 3}) {
        edges_matrix_ = true;
      } else if (dims != std::vector<hsize_t>{3}) {
        bad(edges + ": shape " + join_dims(dims) + ", expected [3] or [3,3]");
      }
      edges_path_ = edges;
    }
    if (!edges_path_.empty()) edges_factor_ = length_unit_factor(edges_path_);

    // The number of frames: every time-dependent dataset must agree; a difference of one frame is
    // what an interrupted append leaves (docs/formats.md), so the complete frames are read.
    hsize_t tmin = lengths_.front().second, tmax = tmin;
    std::string amin = lengths_.front().first, amax = amin;
    for (const auto& l : lengths_) {
      if (l.second < tmin) tmin = l.second, amin = l.first;
      if (l.second > tmax) tmax = l.second, amax = l.first;
    }
    if (tmax - tmin > 1)
      bad(amin + " has " + std::to_string(tmin) + " frames but " + amax + " has " + std::to_string(tmax));
    if (tmax != tmin)
      std::cerr << "warning: " << path_ << ": " << amax << " holds " << tmax << " frames but " << amin << " only "
                << tmin << " (interrupted append?); reading the " << tmin << " complete frames\n";
    frames_ = tmin;
    if (edges_matrix_ && !edges_path_.empty()) check_edges_diagonal();

    // Every element must be sampled at the same steps.
    std::vector<int64_t> step0 = rows<int64_t>(kStepPathFor(), H5T_NATIVE_INT64, 0, frames_);
    for (const auto& s : step_paths_) {
      auto st = rows<int64_t>(s, H5T_NATIVE_INT64, 0, frames_);
      if (st != step0) bad(s + " differs from " + kStepPathFor() + " (elements sampled at different steps)");
    }
    if (!id_.path.empty() && !id_.time_dependent) {
      // Checked once here for the time-independent list.
      auto id = per_particle<int64_t>(id_, H5T_NATIVE_INT64, 0, 0);
      std::vector<int64_t> s = id;
      std::sort(s.begin(), s.end());
      auto it = std::adjacent_find(s.begin(), s.end());
      if (it != s.end()) bad(id_.path + ": duplicate particle id " + std::to_string(*it));
    }

    read_parameters(periodic);
  }
  std::string kStepPathFor() const { return pos_path_ + "/step"; }

  void check_edges_diagonal() {
    Handle d = dataset_open(file_, edges_path_);
    auto e = edges_time_dependent_ ? dataset_read<double>(d, H5T_NATIVE_DOUBLE, edges_path_, 0, frames_)
                                   : dataset_read<double>(d, H5T_NATIVE_DOUBLE, edges_path_);
    for (std::size_t k = 0; k < e.size(); ++k)
      if (k % 9 != 0 && k % 9 != 4 && k % 9 != 8 && e[k] != 0.0) bad(edges_path_ + ": triclinic boxes are not supported");
  }

  void read_parameters(const std::array<bool, 3>& periodic) {
    // Container (frame 0 values; per-frame lid_z / box bounds come from /observables).
    const std::string cp = "/parameters/container";
    if (is_group(file_, cp)) {
      Handle g = group_open(file_, cp);
      try {
        std::string kind = attr_read_string(g, "kind");
        if (kind == "cylinder") {
          container_.kind = Container::Kind::cylinder;
        } else if (kind == "box") {
          container_.kind = Container::Kind::box;
        } else if (kind == "none") {
          container_.kind = Container::Kind::none;
        } else {
          bad(cp + ": unknown container kind '" + kind + "'");
        }
        double f = 1.0;  // metres per stored unit (the mdanalysis profile stores nm)
        if (attr_exists(g, "unit") && !length_factor(attr_read_string(g, "unit"), &f))
          bad(cp + ": unsupported length unit '" + attr_read_string(g, "unit") + "'");
        container_.cylinder.radius = attr_read_double(g, "radius") * f;
        container_.cylinder.height = attr_read_double(g, "height") * f;
        container_.cylinder.lid_z = attr_read_double(g, "lid_z") * f;
        auto lo = attr_read_doubles(g, "lo"), hi = attr_read_doubles(g, "hi"), per = attr_read_doubles(g, "periodic");
        if (lo.size() != 3 || hi.size() != 3 || per.size() != 3) bad(cp + ": lo, hi and periodic must hold 3 values");
        container_.box.lo = Vec3(lo[0], lo[1], lo[2]) * f;
        container_.box.hi = Vec3(hi[0], hi[1], hi[2]) * f;
        for (int i = 0; i < 3; ++i) container_.box.periodic[i] = per[i] != 0.0;
      } catch (const H5Fail& e) {
        bad(cp + ": " + e.what());
      }
      if (container_.kind == Container::Kind::cylinder &&
          !(container_.cylinder.radius > 0.0 && std::isfinite(container_.cylinder.radius)))
        bad(cp + ": cylinder radius must be positive");
      if (container_.kind == Container::Kind::box && !(container_.box.hi.array() > container_.box.lo.array()).all())
        bad(cp + ": box hi must exceed lo on every axis");
    } else if (!edges_path_.empty()) {
      container_.kind = Container::Kind::box;
      container_.box.periodic = periodic;
    }
    // Provenance and units.
    if (is_group(file_, "/parameters/provenance")) {
      Handle g = group_open(file_, "/parameters/provenance");
      auto get = [&](const char* n) { return attr_exists(g, n) ? attr_read_string(g, n) : std::string(); };
      provenance_.tool = get("tool");
      provenance_.version = get("version");
      provenance_.command_line = get("command_line");
      provenance_.input_path = get("input_path");
      provenance_.input_sha256 = get("input_sha256");
      provenance_.created = get("created");
    }
    length_unit_ = "m";
    if (is_group(file_, "/parameters")) {
      Handle g = group_open(file_, "/parameters");
      if (attr_exists(g, "length_unit")) length_unit_ = attr_read_string(g, "length_unit");
    } else {
      std::string u = unit_of(pos_path_ + "/value");
      length_unit_ = u.empty() ? "1" : u;
    }
  }

  std::string path_;
  Handle file_;
  std::string group_, pos_path_, velocity_;
  std::size_t n_ = 0, frames_ = 0;
  bool has_time_ = false;
  double pos_factor_ = 1.0, vel_factor_ = 1.0, radius_factor_ = 1.0, time_factor_ = 1.0, edges_factor_ = 1.0;
  PerParticle radius_, id_, flags_;
  double default_radius_ = 0.0;
  std::vector<std::string> field_names_, int_field_names_, observable_names_;
  bool has_lid_ = false, has_box_lo_ = false, has_box_hi_ = false;
  double lid_factor_ = 1.0, box_lo_factor_ = 1.0, box_hi_factor_ = 1.0;  // metres per stored unit
  std::map<std::string, std::string> units_;  // unit attributes of fields and observables
  std::string edges_path_;
  bool edges_time_dependent_ = false, edges_matrix_ = false;
  Container container_;
  Provenance provenance_;
  std::string length_unit_;
  std::vector<std::pair<std::string, hsize_t>> lengths_;
  std::vector<std::string> step_paths_;
  std::vector<std::string> time_datasets_;
};

}  // namespace

// ---- reading API ------------------------------------------------------------------------------

Trajectory read_h5md(const std::string& path, double default_radius) {
  Reader r(path, default_radius);
  if (r.frames() == 0) r.bad("holds no complete frame");
  Trajectory t;
  t.frames = r.read(0, r.frames());
  t.parameters = r.parameters();
  return t;
}

std::size_t count_h5md_frames(const std::string& path) { return Reader(path).frames(); }

Packing read_h5md_frame(const std::string& path, std::size_t frame_index) {
  Reader r(path);
  if (frame_index >= r.frames())
    throw UsageError(path + ": frame " + std::to_string(frame_index) + " requested but the file holds " +
                     std::to_string(r.frames()) + " frames");
  return std::move(r.read(frame_index, frame_index + 1).front());
}

// ---- the writer -------------------------------------------------------------------------------

namespace {

// The writer behind both write_h5md (one pass into a temporary) and H5mdStreamWriter.
struct StreamCore {
  std::string path;                      // final path
  Handle file;
  bool flush_each = true;
  std::size_t frames_hint = 1024;  // frames the file will hold, when known (chunk sizes)
  std::size_t frames = 0;

  // Layout fixed by the first frame.
  std::size_t n = 0;
  std::vector<int64_t> ids;
  std::vector<double> radius;
  bool has_velocity = false, has_flags = false;
  Container container;  // static parts: kind, cylinder radius/height, periodic
  std::string length_unit;
  Provenance provenance;
  std::vector<std::string> field_names, int_field_names, observable_names;
  std::map<std::string, std::string> units;  // of fields and observables, by name
  // Profile: the particle group and the unit strings of the stored numbers (the values are scaled
  // to them by write_h5md before they reach the writer).
  std::string group = kParticleGroup;
  const char* length_u = "m";
  const char* velocity_u = "m s-1";
  const char* time_u = "s";
  std::string step_path() const { return group + "/position/step"; }
  std::string time_path() const { return group + "/position/time"; }

  const char* unit_of(const std::string& name) const {
    auto it = units.find(name);
    return it == units.end() || it->second.empty() ? nullptr : it->second.c_str();
  }

  Handle step, time, position, velocity, flags, edges, lid_z, box_lo, box_hi;
  std::vector<Handle> fields, int_fields, observables;

  [[noreturn]] void fail(const std::string& what) const { throw Error("cannot write " + path + ": " + what); }

  void take_layout(const Packing& f) {
    n = f.size();
    if (n == 0) fail("the packing holds no particles");
    ids = f.id;
    radius = f.radius;
    has_velocity = f.has_velocity();
    has_flags = !f.flags.empty();
    container = f.container;
    if (container.kind != Container::Kind::box) container.box = frame_bounds(f);  // lo/hi of frame 0
    length_unit = f.length_unit;
    units = f.units;
    provenance = f.provenance;
    for (const auto& kv : f.fields) {
      check_name(kv.first, "field");
      if (kReservedParticleNames.count(kv.first)) fail("field name '" + kv.first + "' is reserved");
      field_names.push_back(kv.first);
    }
    for (const auto& kv : f.int_fields) {
      check_name(kv.first, "int field");
      if (kReservedParticleNames.count(kv.first) || f.fields.count(kv.first))
        fail("int field name '" + kv.first + "' is reserved or also a field");
      int_field_names.push_back(kv.first);
    }
    for (const auto& kv : f.observables) {
      check_name(kv.first, "observable");
      if (kReservedObservables.count(kv.first)) fail("observable name '" + kv.first + "' is reserved");
      observable_names.push_back(kv.first);
    }
    check_frame(f, 0);
  }

  // Every frame must fit the layout of the first one (one id list, one radius list, ...).
  void check_frame(const Packing& f, std::size_t k) const {
    const std::string fr = "frame " + std::to_string(k) + ": ";
    if (f.size() != n) fail(fr + std::to_string(f.size()) + " particles, the file holds " + std::to_string(n));
    if (f.radius.size() != n || f.id.size() != n) fail(fr + "radius/id lists do not have one entry per particle");
    if (f.id != ids) fail(fr + "particle ids differ from the first frame");
    if (f.radius != radius) fail(fr + "radii differ from the first frame (radius is time-independent)");
    if (f.has_velocity() != has_velocity) fail(fr + "velocities present in some frames only");
    if (has_velocity && f.velocity.size() != n) fail(fr + "velocity list size differs from N");
    if (!f.flags.empty() != has_flags || (has_flags && f.flags.size() != n)) fail(fr + "flags inconsistent with the first frame");
    if (f.fields.size() != field_names.size() || f.int_fields.size() != int_field_names.size() ||
        f.observables.size() != observable_names.size())
      fail(fr + "fields or observables differ from the first frame");
    for (const auto& name : field_names) {
      auto it = f.fields.find(name);
      if (it == f.fields.end() || it->second.size() != n) fail(fr + "field '" + name + "' missing or not of size N");
    }
    for (const auto& name : int_field_names) {
      auto it = f.int_fields.find(name);
      if (it == f.int_fields.end() || it->second.size() != n) fail(fr + "int field '" + name + "' missing or not of size N");
    }
    for (const auto& name : observable_names)
      if (!f.observables.count(name)) fail(fr + "observable '" + name + "' missing");
    const Container& c = f.container;
    if (c.kind != container.kind || !same_double(c.cylinder.radius, container.cylinder.radius) ||
        !same_double(c.cylinder.height, container.cylinder.height) || c.box.periodic != container.box.periodic)
      fail(fr + "container differs from the first frame (only lid_z and the box bounds may change)");
    if (f.length_unit != length_unit) fail(fr + "length_unit differs from the first frame");
    for (std::size_t i = 0; i < n; ++i) {
      if (!f.position[i].allFinite()) fail(fr + "non-finite position of id " + std::to_string(f.id[i]));
      if (has_velocity && !f.velocity[i].allFinite()) fail(fr + "non-finite velocity of id " + std::to_string(f.id[i]));
    }
    if (k == 0) {
      for (std::size_t i = 0; i < n; ++i)
        if (!(f.radius[i] > 0.0) || !std::isfinite(f.radius[i])) fail("radius of id " + std::to_string(f.id[i]) + " is not positive");
      std::vector<int64_t> s = ids;
      std::sort(s.begin(), s.end());
      auto it = std::adjacent_find(s.begin(), s.end());
      if (it != s.end()) fail("duplicate particle id " + std::to_string(*it));
    }
  }

  Handle element(hid_t parent, const std::string& name, hid_t file_type, const std::vector<hsize_t>& row,
                 const char* unit) {
    Handle g = group_create(parent, name);
    Handle d = dataset_create_extendible(g, "value", file_type, row, frames_hint);
    if (unit) attr_string(d, "unit", unit);
    // step and time are shared by hard links: one sampling for every element (H5MD 1.1 allows it).
    ckerr(H5Lcreate_hard(file, step_path().c_str(), g, "step", H5P_DEFAULT, H5P_DEFAULT), "link step into " + name);
    ckerr(H5Lcreate_hard(file, time_path().c_str(), g, "time", H5P_DEFAULT, H5P_DEFAULT), "link time into " + name);
    return d;
  }

  void write_parameters(const std::map<std::string, std::string>& parameters) {
    if (path_exists(file, "/parameters/run")) ckerr(H5Ldelete(file, "/parameters/run", H5P_DEFAULT), "replace /parameters/run");
    Handle run = group_create(file, "/parameters/run");
    for (const auto& kv : parameters) {
      if (kv.first.empty()) fail("empty parameter name");
      attr_string(run, kv.first, kv.second);
    }
  }

  void create_layout(const std::map<std::string, std::string>& parameters) {
    {
      Handle h = group_create(file, "/h5md");
      attr_ints(h, "version", {1, 1});
      Handle a = group_create(h, "author");
      const char* user = std::getenv("USER");
      attr_string(a, "name", user && *user ? user : "unknown");
      Handle c = group_create(h, "creator");
      attr_string(c, "name", "granxtal");
      attr_string(c, "version", gx::version());
    }
    Handle all = group_create(file, group);
    Handle box = group_create(all, "box");
    attr_int(box, "dimension", 3);
    std::vector<std::string> boundary(3, "none");
    if (container.kind == Container::Kind::box)
      for (int i = 0; i < 3; ++i) boundary[i] = container.box.periodic[i] ? "periodic" : "none";
    attr_strings(box, "boundary", boundary);

    Handle pos = group_create(all, "position");
    step = dataset_create_extendible(pos, "step", H5T_STD_I64LE, {}, frames_hint);
    time = dataset_create_extendible(pos, "time", H5T_IEEE_F64LE, {}, frames_hint);
    attr_string(time, "unit", time_u);
    position = dataset_create_extendible(pos, "value", H5T_IEEE_F64LE, {n, 3}, frames_hint);
    attr_string(position, "unit", length_u);
    if (container.kind == Container::Kind::box) edges = element(box, "edges", H5T_IEEE_F64LE, {3, 3}, length_u);
    if (has_velocity) velocity = element(all, "velocity", H5T_IEEE_F64LE, {n, 3}, velocity_u);
    {
      dataset_write_full(all, "radius", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, radius.data());
      Handle r = dataset_open(all, "radius");
      attr_string(r, "unit", length_u);
      dataset_write_full(all, "id", H5T_STD_I64LE, H5T_NATIVE_INT64, {n}, ids.data());
    }
    if (has_flags) flags = element(all, "flags", H5T_STD_U32LE, {n}, nullptr);
    for (const auto& name : field_names) fields.push_back(element(all, name, H5T_IEEE_F64LE, {n}, unit_of(name)));
    for (const auto& name : int_field_names) int_fields.push_back(element(all, name, H5T_STD_I32LE, {n}, unit_of(name)));

    Handle obs = group_create(file, "/observables");
    for (const auto& name : observable_names)
      observables.push_back(element(obs, name, H5T_IEEE_F64LE, {}, unit_of(name)));
    if (container.kind == Container::Kind::cylinder) lid_z = element(obs, "lid_z", H5T_IEEE_F64LE, {}, length_u);
    box_lo = element(obs, "box_lo", H5T_IEEE_F64LE, {3}, length_u);
    box_hi = element(obs, "box_hi", H5T_IEEE_F64LE, {3}, length_u);

    Handle par = group_create(file, "/parameters");
    attr_string(par, "length_unit", length_unit);
    {
      Handle c = group_create(par, "container");
      attr_string(c, "kind", kind_name(container.kind));
      attr_string(c, "unit", length_u);  // of radius, height, lid_z, lo, hi
      attr_double(c, "radius", container.cylinder.radius);
      attr_double(c, "height", container.cylinder.height);
      attr_double(c, "lid_z", container.cylinder.lid_z);
      attr_doubles(c, "lo", {container.box.lo.x(), container.box.lo.y(), container.box.lo.z()});
      attr_doubles(c, "hi", {container.box.hi.x(), container.box.hi.y(), container.box.hi.z()});
      attr_ints(c, "periodic", {container.box.periodic[0], container.box.periodic[1], container.box.periodic[2]});
      attr_string(c, "frame", "container frame: axis z, origin at the centre of the bottom plate (box: its own axes)");
    }
    {
      Handle p = group_create(par, "provenance");
      attr_string(p, "tool", provenance.tool);
      attr_string(p, "version", provenance.version);
      attr_string(p, "command_line", provenance.command_line);
      attr_string(p, "input_path", provenance.input_path);
      attr_string(p, "input_sha256", provenance.input_sha256);
      attr_string(p, "created", provenance.created);
    }
    write_parameters(parameters);
  }

  hid_t open_fapl() {
    hid_t fapl = ckid(H5Pcreate(H5P_FILE_ACCESS), "H5Pcreate");
    // The HDF5 1.8 object format (indexed link and attribute storage: fast with thousands of run
    // parameters), readable by any HDF5 >= 1.8, unlike the 1.10 format.
    H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18);
    return fapl;
  }

  void create(const std::string& target, const std::map<std::string, std::string>& parameters) {
    Handle fapl(open_fapl(), H5Pclose);
    hid_t f = H5Fcreate(target.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    if (f < 0) fail("cannot create file (" + h5_detail() + ")");
    file = Handle(f, H5Fclose);
    create_layout(parameters);
    ckerr(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush");
  }

  void reopen(const std::map<std::string, std::string>& parameters, std::size_t keep) {
    std::vector<std::string> resize;
    {
      Reader r(path);  // validates the existing file (InputError when it is broken)
      auto mismatch = [&](const std::string& what) { r.bad("cannot resume: " + what + " differs from the run"); };
      if (r.particles() != n) mismatch("particle count");
      if (r.has_velocity() != has_velocity) mismatch("velocity presence");
      if (r.has_flags() != has_flags) mismatch("flags presence");
      if (r.field_names() != field_names) mismatch("field list");
      if (r.int_field_names() != int_field_names) mismatch("int field list");
      if (r.observable_names() != observable_names) mismatch("observable list");
      if (r.container0().kind != container.kind) mismatch("container kind");
      if (keep > r.frames())
        r.bad("cannot resume: keep " + std::to_string(keep) + " frames but the file holds " + std::to_string(r.frames()));
      if (r.frames() > 0) {
        Packing p0 = std::move(r.read(0, 1).front());
        if (p0.id != ids) mismatch("particle id list");
        if (p0.radius != radius) mismatch("radius list");
      }
      resize = r.time_datasets();
    }
    Handle fapl(open_fapl(), H5Pclose);
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl);
    if (f < 0) throw InputError(path, "cannot open for appending (" + h5_detail() + ")");
    file = Handle(f, H5Fclose);
    for (const auto& d : resize) {
      Handle h = dataset_open(file, d);
      dataset_resize_rows(h, keep, d);
    }
    const std::string g = kParticleGroup;
    step = dataset_open(file, g + "/position/step");
    time = dataset_open(file, g + "/position/time");
    position = dataset_open(file, g + "/position/value");
    if (container.kind == Container::Kind::box) edges = dataset_open(file, g + "/box/edges/value");
    if (has_velocity) velocity = dataset_open(file, g + "/velocity/value");
    if (has_flags) flags = dataset_open(file, g + "/flags/value");
    for (const auto& name : field_names) fields.push_back(dataset_open(file, g + "/" + name + "/value"));
    for (const auto& name : int_field_names) int_fields.push_back(dataset_open(file, g + "/" + name + "/value"));
    for (const auto& name : observable_names) observables.push_back(dataset_open(file, "/observables/" + name + "/value"));
    if (container.kind == Container::Kind::cylinder) lid_z = dataset_open(file, "/observables/lid_z/value");
    box_lo = dataset_open(file, "/observables/box_lo/value");
    box_hi = dataset_open(file, "/observables/box_hi/value");
    write_parameters(parameters);
    ckerr(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush");
    frames = keep;
  }

  void append(const Packing& f) {
    if (!file.valid()) fail("append after close");
    check_frame(f, frames);
    const hsize_t t = frames;
    // Values first, step and time last: a kill in between leaves value datasets one frame longer
    // than step/time, which the reader recognises as an incomplete frame.
    dataset_write_row(position, t, H5T_NATIVE_DOUBLE, f.position.data(), "position");
    if (has_velocity) dataset_write_row(velocity, t, H5T_NATIVE_DOUBLE, f.velocity.data(), "velocity");
    if (has_flags) dataset_write_row(flags, t, H5T_NATIVE_UINT32, f.flags.data(), "flags");
    for (std::size_t j = 0; j < field_names.size(); ++j)
      dataset_write_row(fields[j], t, H5T_NATIVE_DOUBLE, f.fields.at(field_names[j]).data(), field_names[j]);
    for (std::size_t j = 0; j < int_field_names.size(); ++j)
      dataset_write_row(int_fields[j], t, H5T_NATIVE_INT32, f.int_fields.at(int_field_names[j]).data(), int_field_names[j]);
    for (std::size_t j = 0; j < observable_names.size(); ++j) {
      double v = f.observables.at(observable_names[j]);
      dataset_write_row(observables[j], t, H5T_NATIVE_DOUBLE, &v, observable_names[j]);
    }
    if (lid_z.valid()) dataset_write_row(lid_z, t, H5T_NATIVE_DOUBLE, &f.container.cylinder.lid_z, "lid_z");
    const Box bounds = frame_bounds(f);
    dataset_write_row(box_lo, t, H5T_NATIVE_DOUBLE, bounds.lo.data(), "box_lo");
    dataset_write_row(box_hi, t, H5T_NATIVE_DOUBLE, bounds.hi.data(), "box_hi");
    if (edges.valid()) {
      Vec3 e = f.container.box.edges();
      double m[9] = {e.x(), 0, 0, 0, e.y(), 0, 0, 0, e.z()};
      dataset_write_row(edges, t, H5T_NATIVE_DOUBLE, m, "box/edges");
    }
    dataset_write_row(step, t, H5T_NATIVE_INT64, &f.step, "step");
    dataset_write_row(time, t, H5T_NATIVE_DOUBLE, &f.time, "time");
    if (flush_each) ckerr(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush");
    ++frames;
  }

  void close() {
    if (!file.valid()) return;
    for (Handle* h : {&step, &time, &position, &velocity, &flags, &edges, &lid_z, &box_lo, &box_hi}) h->reset();
    fields.clear();
    int_fields.clear();
    observables.clear();
    if (file.release_checked() < 0) fail("closing the file failed (" + h5_detail() + ")");
  }
};

}  // namespace

struct H5mdStreamWriter::Impl : StreamCore {};

H5mdStreamWriter::H5mdStreamWriter(const std::string& path, const Packing& first_frame_layout,
                                   const std::map<std::string, std::string>& parameters, bool truncate,
                                   std::size_t keep_frames)
    : impl_(std::make_unique<Impl>()) {
  quiet_hdf5();
  impl_->path = path;
  impl_->take_layout(first_frame_layout);
  try {
    if (truncate) {
      // The layout is built under a temporary name and renamed once complete, so that the final
      // name only ever holds a readable file; frames are then appended in place.
      AtomicOutput out(path);
      out.require_regular_file("HDF5");
      impl_->create(out.temp_path(), parameters);
      out.commit();
    } else {
      impl_->reopen(parameters, keep_frames);
    }
  } catch (const H5Fail& e) {
    impl_->fail(e.what());
  }
}

H5mdStreamWriter::~H5mdStreamWriter() {
  try {
    impl_->close();
  } catch (...) {
    // A destructor must not throw; an explicit close() reports the failure.
  }
}

void H5mdStreamWriter::append(const Packing& frame) {
  try {
    impl_->append(frame);
  } catch (const H5Fail& e) {
    impl_->fail(e.what());
  }
}

std::size_t H5mdStreamWriter::frames_written() const { return impl_->frames; }

void H5mdStreamWriter::close() {
  try {
    impl_->close();
  } catch (const H5Fail& e) {
    impl_->fail(e.what());
  }
}

namespace {
// The trajectory in the units of MDAnalysis' H5MD reader (nm, ps, nm/ps): it refuses "m". Lengths
// of the container and fields/observables whose unit is "m" or "m2 s-2" are scaled with them.
Trajectory to_mdanalysis_units(const Trajectory& in) {
  constexpr double L = 1e9, T = 1e12, V = L / T;
  Trajectory t = in;
  for (Packing& p : t.frames) {
    for (auto& x : p.position) x *= L;
    for (auto& x : p.velocity) x *= V;
    for (auto& r : p.radius) r *= L;
    p.time *= T;
    Cylinder& c = p.container.cylinder;
    c.radius *= L;
    c.height *= L;
    c.lid_z *= L;
    p.container.box.lo *= L;
    p.container.box.hi *= L;
    for (auto& [name, unit] : p.units) {
      const double f = unit == "m" ? L : unit == "m s-1" ? V : unit == "m2 s-2" ? V * V : 1.0;
      if (f == 1.0) continue;
      if (auto it = p.fields.find(name); it != p.fields.end())
        for (double& v : it->second) v *= f;
      if (auto it = p.observables.find(name); it != p.observables.end()) it->second *= f;
      unit = unit == "m" ? "nm" : unit == "m s-1" ? "nm ps-1" : "nm2 ps-2";
    }
  }
  return t;
}

void write_h5md_profiled(const std::string& path, const Trajectory& trajectory, const char* group,
                         const char* length_u, const char* velocity_u, const char* time_u) {
  quiet_hdf5();
  if (trajectory.frames.empty()) throw Error("cannot write " + path + ": trajectory has no frames");
  AtomicOutput out(path);
  out.require_regular_file("HDF5");
  StreamCore w;
  w.path = path;
  w.group = group;
  w.length_u = length_u;
  w.velocity_u = velocity_u;
  w.time_u = time_u;
  w.flush_each = false;
  w.frames_hint = trajectory.frames.size();
  w.take_layout(trajectory.frames.front());
  try {
    w.create(out.temp_path(), trajectory.parameters);
    for (const auto& f : trajectory.frames) w.append(f);
    w.close();
  } catch (const H5Fail& e) {
    w.fail(e.what());
  }
  out.commit();
}
}  // namespace

void write_h5md(const std::string& path, const Trajectory& trajectory, H5mdProfile profile) {
  if (profile == H5mdProfile::mdanalysis) {
    write_h5md_profiled(path, to_mdanalysis_units(trajectory), "/particles/trajectory", "nm", "nm ps-1", "ps");
    return;
  }
  write_h5md_profiled(path, trajectory, kParticleGroup, "m", "m s-1", "s");
}

}  // namespace gx
