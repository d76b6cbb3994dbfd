#include "gx/sim/contact_model.hpp"

#include "gx/errors.hpp"

namespace gx::sim {

namespace {
struct NormalEntry {
  const char* name;
  NormalModel model;
};
struct TangentialEntry {
  const char* name;
  TangentialModel model;
};
constexpr NormalEntry kNormalTable[] = {{"hertz", NormalModel::hertz}};
constexpr TangentialEntry kTangentialTable[] = {
    {"none", TangentialModel::none},
    {"history", TangentialModel::history}};
}  // namespace

NormalModel parse_normal_model(const std::string& name) {
  for (const auto& e : kNormalTable)
    if (name == e.name) return e.model;
  throw UsageError("unknown normal contact model '" + name + "' (known: hertz)");
}
TangentialModel parse_tangential_model(const std::string& name) {
  for (const auto& e : kTangentialTable)
    if (name == e.name) return e.model;
  throw UsageError("unknown tangential contact model '" + name + "' (known: history, none)");
}
const char* normal_model_name(NormalModel m) {
  for (const auto& e : kNormalTable)
    if (e.model == m) return e.name;
  return "?";
}
const char* tangential_model_name(TangentialModel m) {
  return m == TangentialModel::history ? "history" : "none";
}

}  // namespace gx::sim
