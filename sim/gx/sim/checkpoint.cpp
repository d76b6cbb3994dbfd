#include "gx/sim/checkpoint.hpp"

#include <cstring>
#include <fstream>
#include <type_traits>
#include <vector>

#include "gx/atomic_file.hpp"
#include "gx/errors.hpp"

namespace gx::sim {

namespace {
constexpr char kMagic[8] = {'G', 'X', 'D', 'E', 'M', 'C', 'K', 'P'};
constexpr std::uint32_t kVersion = 2;  // 2: + force-loop row partition

class Out {
 public:
  explicit Out(std::ofstream& s) : s_(s) {}
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    s_.write(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void str(const std::string& v) {
    pod<std::uint64_t>(v.size());
    s_.write(v.data(), static_cast<std::streamsize>(v.size()));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod<std::uint64_t>(v.size());
    s_.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  }

 private:
  std::ofstream& s_;
};

class In {
 public:
  In(std::ifstream& s, std::string path) : s_(s), path_(std::move(path)) {}
  template <class T>
  T pod() {
    T v{};
    s_.read(reinterpret_cast<char*>(&v), sizeof(T));
    check();
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    if (n > (1u << 30)) throw InputError(path_, "corrupt checkpoint (string length)");
    std::string v(n, '\0');
    s_.read(v.data(), static_cast<std::streamsize>(n));
    check();
    return v;
  }
  template <class T>
  std::vector<T> vec() {
    const auto n = pod<std::uint64_t>();
    if (n > (1ull << 34) / sizeof(T)) throw InputError(path_, "corrupt checkpoint (array length)");
    std::vector<T> v(n);
    s_.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    check();
    return v;
  }

 private:
  void check() {
    if (!s_) throw InputError(path_, "truncated checkpoint");
  }
  std::ifstream& s_;
  std::string path_;
};

void write_header(Out& o, const CheckpointHeader& h) {
  o.pod<std::uint64_t>(h.config.size());
  for (const auto& [k, v] : h.config) {
    o.str(k);
    o.str(v);
  }
  o.str(h.output_path);
  o.pod(h.state.stage);
  o.pod(h.state.stage_t0);
  o.pod(h.state.stage_step0);
  o.pod(h.state.moved);
  o.pod(h.state.periods_done);
  o.pod(h.state.frames_written);
  o.str(h.state.rng_state);
  o.pod(h.state.last_f6);
}

CheckpointHeader read_header(In& in) {
  CheckpointHeader h;
  const auto n = in.pod<std::uint64_t>();
  for (std::uint64_t i = 0; i < n; ++i) {
    std::string k = in.str();
    h.config[k] = in.str();
  }
  h.output_path = in.str();
  h.state.stage = in.pod<int>();
  h.state.stage_t0 = in.pod<double>();
  h.state.stage_step0 = in.pod<long long>();
  h.state.moved = in.pod<int>();
  h.state.periods_done = in.pod<long long>();
  h.state.frames_written = in.pod<std::uint64_t>();
  h.state.rng_state = in.str();
  h.state.last_f6 = in.pod<double>();
  return h;
}

void open_in(std::ifstream& s, const std::string& path) {
  s.open(path, std::ios::binary);
  if (!s) throw InputError(path, "cannot open checkpoint");
  char magic[8];
  s.read(magic, 8);
  if (!s || std::memcmp(magic, kMagic, 8) != 0) throw InputError(path, "not a demsim checkpoint");
  std::uint32_t version = 0;
  s.read(reinterpret_cast<char*>(&version), sizeof(version));
  if (!s || version != kVersion) throw InputError(path, "unsupported checkpoint version");
}
}  // namespace

void write_checkpoint(const std::string& path, const CheckpointHeader& header, const DemSystem& csys) {
  DemSystem& sys = const_cast<DemSystem&>(csys);  // accessors only; nothing is modified
  AtomicOutput atomic(path);
  atomic.require_regular_file("checkpoint");
  {
    std::ofstream s(atomic.temp_path(), std::ios::binary | std::ios::trunc);
    if (!s) throw Error("cannot write checkpoint " + atomic.temp_path());
    s.write(kMagic, 8);
    s.write(reinterpret_cast<const char*>(&kVersion), sizeof(kVersion));
    Out o(s);
    write_header(o, header);
    auto& p = sys.particles();
    for (auto* a : p.double_arrays()) o.vec(*a);
    o.vec(p.id);
    o.vec(sys.list().start_mut());
    o.vec(sys.list().neighbours_mut());
    o.vec(sys.list().reference_mut());
    o.pod<std::uint64_t>(sys.list().builds_mut());
    o.vec(sys.history().pair_xi);
    o.vec(sys.history().wall_xi);
    const Walls& w = sys.walls();
    o.pod(w.cylinder.radius);
    o.pod(w.bottom.amplitude);
    o.pod(w.bottom.frequency);
    o.pod(w.bottom.t0);
    o.pod<int>(w.bottom.active);
    o.pod<int>(w.lid.present);
    o.pod(w.lid.mass);
    o.pod(w.lid.z);
    o.pod(w.lid.v);
    o.pod(w.lid.f);
    o.pod(sys.time());
    o.pod(sys.step_count());
    o.pod(sys.params().viscous);
    o.pod(sys.params().dt);
    o.pod(sys.params().skin);
    o.vec(sys.partition_mut());
    const char end[4] = {'E', 'N', 'D', '!'};
    s.write(end, 4);
    s.flush();
    if (!s) throw Error("writing checkpoint " + atomic.temp_path() + " failed (disk full?)");
  }
  atomic.commit();
}

CheckpointHeader read_checkpoint_header(const std::string& path) {
  std::ifstream s;
  open_in(s, path);
  In in(s, path);
  return read_header(in);
}

void read_checkpoint_state(const std::string& path, DemSystem& sys) {
  std::ifstream s;
  open_in(s, path);
  In in(s, path);
  (void)read_header(in);
  auto& p = sys.particles();
  for (auto* a : p.double_arrays()) *a = in.vec<double>();
  p.id = in.vec<int64_t>();
  const std::size_t n = p.id.size();
  for (auto* a : p.double_arrays())
    if (a->size() != n) throw InputError(path, "corrupt checkpoint (array sizes differ)");
  sys.list().start_mut() = in.vec<uint32_t>();
  sys.list().neighbours_mut() = in.vec<uint32_t>();
  sys.list().reference_mut() = in.vec<double>();
  sys.list().builds_mut() = in.pod<std::uint64_t>();
  sys.history().pair_xi = in.vec<double>();
  sys.history().wall_xi = in.vec<double>();
  if (sys.list().start_mut().size() != n + 1 || sys.list().reference_mut().size() != 3 * n ||
      sys.history().wall_xi.size() != static_cast<std::size_t>(kWallCount) * 3 * n)
    throw InputError(path, "corrupt checkpoint (list sizes)");
  Walls& w = sys.walls();
  w.cylinder.radius = in.pod<double>();
  w.bottom.amplitude = in.pod<double>();
  w.bottom.frequency = in.pod<double>();
  w.bottom.t0 = in.pod<double>();
  w.bottom.active = in.pod<int>() != 0;
  w.lid.present = in.pod<int>() != 0;
  w.lid.mass = in.pod<double>();
  w.lid.z = in.pod<double>();
  w.lid.v = in.pod<double>();
  w.lid.f = in.pod<double>();
  const double t = in.pod<double>();
  const long long step = in.pod<long long>();
  sys.set_clock(t, step);
  sys.set_viscous(in.pod<double>());
  const double dt = in.pod<double>();
  const double skin = in.pod<double>();
  if (dt != sys.params().dt) throw InputError(path, "checkpoint time step differs from its configuration");
  sys.restore_skin(skin);
  sys.update_uniformity();
  sys.refresh_list_state();
  sys.partition_mut() = in.vec<uint32_t>();  // checked against the thread count at the next evaluation
  char end[4];
  s.read(end, 4);
  if (!s || std::memcmp(end, "END!", 4) != 0) throw InputError(path, "truncated checkpoint");
}

}  // namespace gx::sim
