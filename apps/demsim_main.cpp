// demsim: the built-in DEM simulator of the seed paper's protocol (see sim/gx/sim/protocol.hpp).
//   demsim run [PROTOCOL.toml] [--preset D30] [--set key=value ...] [--initial PACKING] [--like exp.h5]
//              [--until-F6 X] -o sim.h5 [--checkpoint FILE]
//   demsim resume CHECKPOINT
//   demsim export-liggghts [PROTOCOL.toml] [--preset ..] [--set ..] -o DIR
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <csignal>
#include <cmath>
#include <cstdlib>
#include <iostream>

#include "gx/atomic_file.hpp"
#include "gx/cli_main.hpp"
#include "gx/version.hpp"
#include "gx/errors.hpp"
#include "gx/formats.hpp"
#include "gx/output_policy.hpp"
#include "gx/h5md.hpp"
#include "gx/sim/checkpoint.hpp"
#include "gx/sim/config.hpp"
#include "gx/sim/liggghts_export.hpp"
#include "gx/sim/protocol.hpp"

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_signal(int sig) {
  if (g_interrupted) {  // second signal: give up at once
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
  g_interrupted = 1;
}
void install_signal_handlers() {
  // Make gx::AtomicOutput install its handlers first (once), then take over: a signal only sets a
  // flag; the run writes a checkpoint, closes sim.h5 and exits.
  gx::register_temp_for_signal_cleanup("");
  gx::unregister_temp_for_signal_cleanup("");
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

struct ConfigOptions {
  std::string protocol, preset, initial, like;
  std::vector<std::string> sets;
  double until_f6 = -1;
  int threads = -1;  // --threads N: the same as --set threads=N
};

void add_config_options(CLI::App* app, ConfigOptions& o) {
  app->add_option("protocol", o.protocol, "protocol file (TOML); every key: docs/demsim.md")->check(CLI::ExistingFile);
  app->add_option("--preset", o.preset, "Table 1 geometry: D30, D40, D50, D60");
  app->add_option("--set", o.sets, "override one key: section.key=value (repeatable)");
  app->add_option("--threads", o.threads, "OpenMP threads of the force loop (the key `threads`; 0: all cores)")
      ->check(CLI::Range(0, 1024));
}

gx::sim::Config build_config(const ConfigOptions& o) {
  gx::sim::Config c;
  if (!o.preset.empty()) c.apply_preset(o.preset);
  if (!o.protocol.empty()) c.load_toml(o.protocol);
  if (!o.like.empty()) {
    const gx::Packing f = gx::read_h5md_frame(o.like, 0);
    if (f.size() == 0) throw gx::InputError(o.like, "no particles");
    double rsum = 0, top = 0;
    for (std::size_t i = 0; i < f.size(); ++i) {
      rsum += f.radius[i];
      top = std::max(top, f.position[i].z() + f.radius[i]);
    }
    if (f.container.kind != gx::Container::Kind::cylinder || !(f.container.cylinder.radius > 0))
      throw gx::InputError(o.like, "not a cylinder packing: --like needs the container diameter");
    const double h = std::isfinite(f.container.cylinder.height) ? f.container.cylinder.height : top;
    auto num = [](double v) {
      std::ostringstream s;
      s.precision(17);
      s << v;
      return s.str();
    };
    c.set_value("container.diameter", num(2 * f.container.cylinder.radius), "");
    c.set_value("particles.diameter", num(2 * rsum / f.size()), "");
    c.set_value("particles.count", std::to_string(f.size()), "");
    c.set_value("container.height", num(h), "");
  }
  if (o.until_f6 >= 0) {
    std::ostringstream s;
    s.precision(17);
    s << o.until_f6;
    c.set_value("until_f6", s.str(), "");
  }
  for (const auto& s : o.sets) c.set(s);
  if (o.threads >= 0) c.set_value("threads", std::to_string(o.threads), "--threads");
  return c;
}

// --json FILE: the run's outcome for scripts (same meaning as in analyze and compare: a summary).
void write_run_json(const std::string& path, const gx::sim::Protocol& proto, const std::string& out, bool done) {
  if (path.empty()) return;
  nlohmann::json j;
  j["tool"] = "demsim";
  j["granxtal_version"] = gx::version();
  j["output"] = out;
  j["completed"] = done;
  j["frames"] = proto.state().frames_written;
  j["periods_done"] = proto.state().periods_done;
  j["last_F6"] = proto.state().last_f6;
  gx::write_whole_file(path, j.dump(2) + "\n");
}

int run_protocol(gx::sim::Protocol& proto, const std::string& out, const std::string& ckpt, bool quiet,
                 const std::string& json, bool fresh) {
  install_signal_handlers();
  if (proto.output_in_progress() != out && !quiet)
    std::cerr << "demsim: " << out << " exists: the run writes " << proto.output_in_progress()
              << " and replaces " << out << " only when it is complete\n";
  // Test hook (tests/cli/demsim_small.sh): raise SIGINT once this many vibration periods are done,
  // so that the interrupt/resume path is exercised deterministically through the real handler.
  const char* hook = std::getenv("GX_DEMSIM_SIGINT_AFTER_PERIODS");
  const long long sigint_after = hook ? std::atoll(hook) : -1;
  bool done = false;
  try {
    done = proto.run(
      [&] {
        if (sigint_after >= 0 && !g_interrupted && proto.state().stage == gx::sim::Protocol::kVibrate &&
            proto.state().periods_done >= sigint_after)
          std::raise(SIGINT);
        return g_interrupted != 0;
      },
      quiet ? nullptr : &std::cerr);
  } catch (const gx::InputError&) {
    throw;
  } catch (const gx::Error&) {
    // A write failed (a full disk): a file this run created cannot be trusted, so it does not stay
    // under the output name pretending to be valid. A resumed run's file keeps its earlier frames.
    if (fresh) std::remove(proto.output_in_progress().c_str());
    throw;
  }
  write_run_json(json, proto, out, done);
  if (!done) {
    std::cerr << "demsim: interrupted; " << proto.output_in_progress() << " holds " << proto.state().frames_written
              << " frames; continue with: demsim resume " << ckpt << "\n";
    return 130;
  }
  if (!quiet) std::cerr << "demsim: wrote " << out << " (" << proto.state().frames_written << " frames)\n";
  return 0;
}

// Provenance of sim.h5: the tool, its command line and the file the run started from (--initial,
// else --like, else the protocol file) with its checksum.
gx::Provenance run_provenance(int argc, char** argv, const ConfigOptions& o) {
  gx::Provenance p;
  p.tool = "demsim";
  p.version = gx::version();
  p.command_line = gx::command_line(argc, argv);
  p.input_path = !o.initial.empty() ? o.initial : !o.like.empty() ? o.like : o.protocol;
  if (!p.input_path.empty()) p.input_sha256 = gx::sha256_file(p.input_path);
  p.created = gx::utc_now_iso8601();
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  return gx::run_main("demsim", [&]() -> int {
    CLI::App app{"demsim: DEM simulation of the vibrated sphere packing protocol (seed paper, Table 1)"};
    app.require_subcommand(1);
    ConfigOptions ro, eo;
    std::string out, ckpt, resume_path, deck_dir, json;
    gx::CommonOptions common;
    gx::add_common_options(app, "demsim", common, false,
                           "demsim run --preset D30 --threads 2 -o sim.h5      demsim resume sim.h5.ckpt");
    app.fallthrough();  // -q, -v may follow the subcommand
    auto* run = app.add_subcommand("run", "insert, settle, vibrate, relax; write sim.h5");
    add_config_options(run, ro);
    run->add_option("--initial", ro.initial, "start from this packing (sim.h5 frame 0, exp.h5, LIGGGHTS dump, xyz)");
    run->add_option("--like", ro.like, "take D, d, N and bed height from this experiment (exp.h5)");
    run->add_option("--until-F6", ro.until_f6, "stop vibrating when F6 reaches this value");
    run->add_option("-o,--output", out, "output sim.h5")->required();
    run->add_option("--checkpoint", ckpt, "checkpoint file (default: OUTPUT.ckpt)");
    run->add_option("--json", json, "summary JSON of the run (frames, periods done, last F6; - for stdout)");
    auto* res = app.add_subcommand("resume", "continue a run from its checkpoint");
    res->add_option("checkpoint", resume_path, "checkpoint file")->required();
    res->add_option("--json", json, "summary JSON of the run (frames, periods done, last F6; - for stdout)");
    auto* exp = app.add_subcommand("export-liggghts", "write a LIGGGHTS input deck for the same protocol");
    add_config_options(exp, eo);
    exp->add_option("-o,--output", deck_dir, "output folder of the deck")->required();
    if (!gx::parse_or_help(app, argc, argv)) return gx::kExitOk;  // --help; parse errors: exit 2

    if (*run) {
      const gx::sim::Config cfg = build_config(ro);
      if (ckpt.empty()) ckpt = out + ".ckpt";
      gx::check_outputs({{ro.protocol, ro.initial, ro.like}, {out, ckpt}, {}});
      gx::sim::Protocol proto(cfg, out, ckpt);
      proto.set_provenance(run_provenance(argc, argv, ro));
      if (!common.quiet) gx::sim::print_settings(std::cerr, proto.settings());
      if (!ro.initial.empty()) {
        gx::Trajectory t = gx::read_any(ro.initial);
        if (t.frames.empty()) throw gx::InputError(ro.initial, "no frames");
        gx::Packing& f = t.frames.front();
        f.provenance.input_path = ro.initial;
        gx::validate_packing(f, ro.initial);
        proto.start_from_packing(f);
      } else {
        proto.insert_random();
      }
      return run_protocol(proto, out, ckpt, common.quiet, json, true);
    }
    if (*res) {
      const gx::sim::CheckpointHeader h = gx::sim::read_checkpoint_header(resume_path);
      gx::sim::Config cfg;
      cfg.set_all(h.config);
      gx::sim::Protocol proto(cfg, h.output_path, resume_path);
      if (!common.quiet) gx::sim::print_settings(std::cerr, proto.settings());
      proto.resume();
      if (!common.quiet)
        std::cerr << "demsim: resuming at t = " << proto.system().time() << " s, step " << proto.system().step_count()
                  << ", " << proto.state().periods_done << " periods done\n";
      return run_protocol(proto, h.output_path, resume_path, common.quiet, json, false);
    }
    if (*exp) {
      gx::check_outputs({{eo.protocol}, {}, {deck_dir}});
      const gx::sim::Config cfg = build_config(eo);
      const gx::sim::RunSettings s = gx::sim::derive_settings(cfg);
      gx::sim::write_liggghts_deck(deck_dir, cfg, s);
      std::cerr << "demsim: wrote " << deck_dir << "/in.demsim (run: cd " << deck_dir << " && liggghts -in in.demsim)\n";
      return 0;
    }
    return 0;
  });
}
