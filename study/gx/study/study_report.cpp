#include "gx/study/study_report.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "gx/atomic_file.hpp"
#include "gx/cmp/report_text.hpp"
#include "gx/errors.hpp"
#include "gx/study/phase_rule.hpp"
#include "gx/version.hpp"

namespace gx::study {

namespace fs = std::filesystem;

namespace {

std::string fmt(double v, int prec = 4) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

struct RunRow {
  std::string label, hash, state;
  double f6_final = NAN, gamma_final = NAN, f6_initial = NAN, periods = NAN;
};

std::vector<RunRow> run_rows(const StudyData& d) {
  std::vector<RunRow> rows;
  for (const auto& r : d.runs()) {
    RunRow row{r.label, r.hash, r.done ? "done" : "not finished"};
    if (r.done) {
      const Series& s = r.series;
      const int last = s.relaxed() >= 0 ? s.relaxed() : int(s.size()) - 1;
      const int first = s.settled() >= 0 ? s.settled() : 0;
      if (last >= 0) row.f6_final = s.F6[last], row.gamma_final = s.gamma[last], row.periods = s.periods[last];
      if (s.size()) row.f6_initial = s.F6[first];
    }
    rows.push_back(row);
  }
  return rows;
}

std::string html_page(const StudyData& d, const std::vector<RunRow>& rows, const std::vector<cmp::FigureRecord>& figs,
                      const std::vector<StudyFigures::PhaseCell>& phases) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>granxtal study " << cmp::html_escape(d.name)
    << "</title>\n<style>body{font-family:sans-serif;max-width:1400px;margin:auto;padding:1em}"
       "img{max-width:100%;border:1px solid #ccc}table{border-collapse:collapse}td,th{border:1px solid #bbb;"
       "padding:2px 6px;text-align:left}figure{margin:1.5em 0}</style></head><body>\n";
  h << "<h1>Study " << cmp::html_escape(d.name) << "</h1>\n<p>granxtal " << cmp::html_escape(gx::version()) << ". Figures follow the seed paper's "
    << "numbering (Figs. 1-8); each has its data (.dat) and a gnuplot script (.gp) beside it.</p>\n";
  h << "<h2>Runs</h2>\n<table><tr><th>run</th><th>hash</th><th>state</th><th>periods</th><th>F6 initial</th>"
       "<th>F6 final (relaxed)</th><th>&gamma; final</th></tr>\n";
  for (const auto& r : rows)
    h << "<tr><td>" << cmp::html_escape(r.label) << "</td><td><code>" << r.hash << "</code></td><td>" << r.state << "</td><td>"
      << fmt(r.periods, 0) << "</td><td>" << fmt(r.f6_initial) << "</td><td>" << fmt(r.f6_final) << "</td><td>"
      << fmt(r.gamma_final) << "</td></tr>\n";
  h << "</table>\n";
  if (!phases.empty()) {
    h << "<h2>Phases (Fig. 2)</h2>\n<p>Rule: docs/study.md \"Phase rule\" (F6 of the CW and BW layers, contrast 0.10, "
         "drop 0.10).</p>\n<table><tr><th>geometry</th><th>amplitude</th><th>periods</th><th>phase</th><th>leading mode</th></tr>\n";
    for (const auto& p : phases)
      h << "<tr><td>" << cmp::html_escape(value_label(d.geometry_axis, p.geometry)) << "</td><td>"
        << cmp::html_escape(value_label(d.amplitude_axis, p.amplitude)) << "</td><td>" << fmt(p.periods, 0) << "</td><td>"
        << phase_name(p.phase) << "</td><td>" << (p.leader > 0 ? "cylindrical" : p.leader < 0 ? "bottom" : "-")
        << "</td></tr>\n";
    h << "</table>\n";
  }
  h << "<h2>Figures</h2>\n";
  for (const auto& f : figs) {
    h << "<figure id=\"" << cmp::html_escape(f.name) << "\"><figcaption><b>" << cmp::html_escape(f.name) << "</b>: " << cmp::html_escape(f.title);
    if (!f.pdf.empty()) h << " (<a href=\"" << cmp::html_escape(f.pdf) << "\">PDF</a>, <a href=\"" << cmp::html_escape(f.name) << ".gp\">script</a>)";
    if (!f.note.empty()) h << " <i>" << cmp::html_escape(f.note) << "</i>";
    h << "</figcaption>\n";
    if (!f.png.empty()) h << "<img src=\"" << cmp::html_escape(f.png) << "\" alt=\"" << cmp::html_escape(f.title) << "\">\n";
    h << "</figure>\n";
  }
  h << "</body></html>\n";
  return h.str();
}

nlohmann::json report_json(const StudyData& d, const std::vector<RunRow>& rows, const std::vector<cmp::FigureRecord>& figs,
                           const std::vector<StudyFigures::PhaseCell>& phases) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json j;
  j["schema_version"] = 1;
  j["study"] = d.name;
  j["granxtal_version"] = gx::version();
  for (const auto& r : rows)
    j["runs"].push_back({{"label", r.label}, {"hash", r.hash}, {"state", r.state}, {"periods", num(r.periods)},
                         {"F6_initial", num(r.f6_initial)}, {"F6_final", num(r.f6_final)},
                         {"gamma_final", num(r.gamma_final)}});
  for (const auto& f : figs)
    j["figures"].push_back({{"name", f.name}, {"title", f.title}, {"png", f.png}, {"pdf", f.pdf}, {"files", f.files},
                            {"note", f.note}});
  j["phases"] = nlohmann::json::array();
  for (const auto& p : phases)
    j["phases"].push_back({{"geometry", p.geometry}, {"amplitude", p.amplitude}, {"periods", p.periods},
                           {"phase", p.phase}, {"phase_name", phase_name(p.phase)}, {"leader", p.leader}});
  return j;
}

}  // namespace

void StudyReport::compute(const std::string& study_dir, const std::string& out) {
  StudyData data;
  data.load(study_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw Error("cannot create " + out + ": " + ec.message());
  cmp::Terminals term;
  if (opt_.figures.render) term = cmp::probe_terminals(opt_.figures.gnuplot);
  cmp::GnuplotWriter w(out, term, opt_.figures, cmp::colours_for(opt_.figures.palette));
  StudyFigures figs(data, w, out);
  figs.write_all(opt_.exp);
  const std::vector<RunRow> rows = run_rows(data);
  total_ = rows.size();
  done_ = 0;
  for (const auto& r : rows) done_ += r.state == "done";
  figures_ = figs.figures().size();
  rendered_ = 0;
  for (const auto& f : figs.figures()) rendered_ += !f.png.empty();
  write_whole_file(out + "/report.json", report_json(data, rows, figs.figures(), figs.phases()).dump(2) + "\n");
  write_whole_file(out + "/index.html", html_page(data, rows, figs.figures(), figs.phases()));
}

}  // namespace gx::study
