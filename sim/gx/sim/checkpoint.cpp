#include "gx/sim/checkpoint.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <type_traits>
#include <vector>

#include "gx/atomic_file.hpp"
#include "gx/errors.hpp"
#include "gx/sha256.hpp"

namespace gx::sim {

namespace {
constexpr char kMagic[8] = {'G', 'X', 'D', 'E', 'M', 'C', 'K', 'P'};
// 2: + force-loop row partition; 3: + SHA-256 of everything before it, then "END!" (a flipped bit
// resumed silently with wrong data, or crashed in the force loop on a broken neighbour list).
constexpr std::uint32_t kVersion = 3;
constexpr std::size_t kDigest = 32, kTail = 4;

class Out {
 public:
  explicit Out(std::ostream& s) : s_(s) {}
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
  std::ostream& s_;
};

class In {
 public:
  In(std::istream& s, std::string path) : s_(s), path_(std::move(path)) {}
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
  std::istream& s_;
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

// The whole file, checked before anything is parsed: magic, version, the SHA-256 of the payload
// and the end mark. Returns a stream over magic + version + payload.
std::istringstream open_in(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path, "cannot open checkpoint");
  std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) throw InputError(path, "cannot read checkpoint");
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0) throw InputError(path, "not a demsim checkpoint");
  std::uint32_t version = 0;
  if (bytes.size() >= 12) std::memcpy(&version, bytes.data() + 8, sizeof(version));
  if (version != kVersion) throw InputError(path, "unsupported checkpoint version " + std::to_string(version));
  if (bytes.size() < 12 + kDigest + kTail || bytes.compare(bytes.size() - kTail, kTail, "END!") != 0)
    throw InputError(path, "truncated checkpoint");
  const std::size_t body = bytes.size() - kDigest - kTail;
  Sha256 h;
  h.update(bytes.data(), body);
  const auto d = h.digest();
  if (std::memcmp(d.data(), bytes.data() + body, kDigest) != 0)
    throw InputError(path, "corrupt checkpoint (SHA-256 of its contents does not match)");
  bytes.resize(body);
  std::istringstream s(std::move(bytes));
  s.seekg(12);
  return s;
}
// Field by field, what the force loop relies on (the SHA-256 guards against damage; this against a
// checkpoint that is whole but wrong): finite state, positive radii and masses, a neighbour list
// whose offsets rise to its length and whose indices name particles.
void validate_state(const std::string& path, DemSystem& sys) {
  auto& p = sys.particles();
  const std::size_t n = p.id.size();
  if (n == 0) throw InputError(path, "corrupt checkpoint (no particles)");
  for (auto* a : p.double_arrays())
    for (double v : *a)
      if (!std::isfinite(v)) throw InputError(path, "corrupt checkpoint (non-finite particle state)");
  for (double r : p.radius)
    if (!(r > 0)) throw InputError(path, "corrupt checkpoint (radius not positive)");
  const auto& start = sys.list().start_mut();
  const auto& nb = sys.list().neighbours_mut();
  if (start.front() != 0 || start.back() != nb.size()) throw InputError(path, "corrupt checkpoint (neighbour list)");
  for (std::size_t i = 0; i < n; ++i)
    if (start[i] > start[i + 1]) throw InputError(path, "corrupt checkpoint (neighbour list offsets)");
  for (uint32_t j : nb)
    if (j >= n) throw InputError(path, "corrupt checkpoint (neighbour index out of range)");
  for (double v : sys.history().pair_xi)
    if (!std::isfinite(v)) throw InputError(path, "corrupt checkpoint (slip history)");
}

}  // namespace

void write_checkpoint(const std::string& path, const CheckpointHeader& header, const DemSystem& csys) {
  DemSystem& sys = const_cast<DemSystem&>(csys);  // accessors only; nothing is modified
  AtomicOutput atomic(path);
  atomic.require_regular_file("checkpoint");
  {
    std::ostringstream s(std::ios::binary);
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
    std::string bytes = std::move(s).str();
    Sha256 h;
    h.update(bytes.data(), bytes.size());
    const auto d = h.digest();
    bytes.append(reinterpret_cast<const char*>(d.data()), d.size());
    bytes.append("END!", kTail);
    std::ofstream f(atomic.temp_path(), std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    f.flush();
    if (!f) throw Error("cannot write checkpoint " + atomic.temp_path() + ": " + std::strerror(errno));
  }
  atomic.commit();
}

CheckpointHeader read_checkpoint_header(const std::string& path) {
  std::istringstream s = open_in(path);
  In in(s, path);
  CheckpointHeader h = read_header(in);
  if (h.state.stage < 0 || h.state.stage > 4 || !(h.state.periods_done >= 0) || h.output_path.empty())
    throw InputError(path, "corrupt checkpoint (run state)");
  return h;
}

void read_checkpoint_state(const std::string& path, DemSystem& sys) {
  std::istringstream s = open_in(path);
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
  validate_state(path, sys);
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
  if (s.peek() != std::char_traits<char>::eof()) throw InputError(path, "corrupt checkpoint (trailing data)");
}

}  // namespace gx::sim
