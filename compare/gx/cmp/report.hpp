// The comparison's report: report.md (human), report.html (self-contained: the PNGs embedded as
// base64 data URIs, no external files), report.json (every number, the provenance of both inputs;
// "schema_version" below, bumped on any incompatible change), and the one-screen stdout summary.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gx/cmp/compare_run.hpp"
#include "gx/cmp/figures.hpp"

namespace gx::cmp {

inline constexpr const char* kReportSchemaVersion = "1.0.0";

struct ReportContext {
  std::string command_line;
  std::string created;  // ISO 8601 UTC
  Palette palette = Palette::standard;
  std::vector<std::string> warnings;  // result warnings plus figure warnings
};

nlohmann::json report_json(const CompareResult& result, const std::vector<FigureRecord>& figures, const ReportContext& ctx);
std::string report_markdown(const CompareResult& result, const std::vector<FigureRecord>& figures, const ReportContext& ctx);
// `dir` holds the rendered PNGs, which are read and embedded.
std::string report_html(const CompareResult& result, const std::vector<FigureRecord>& figures, const ReportContext& ctx,
                        const std::string& dir);
// Writes report.md, report.html and report.json into dir.
void write_reports(const CompareResult& result, const std::vector<FigureRecord>& figures, const ReportContext& ctx,
                   const std::string& dir);
// One screen: F6_exp, matched time and F6_sim, the main distances with intervals and noise floors.
std::string summary_text(const CompareResult& result);

std::string base64_encode(const std::string& bytes);

}  // namespace gx::cmp
