// ParaView output (formats.hpp: write_vtp, write_pvd). VTK XML PolyData: one vertex per sphere;
// point arrays radius, id, velocity (3 components), flags and every field; field data TimeValue,
// step and every observable. Arrays are ASCII (readable, exact: shortest round-trip text), except a
// Float64 array holding NaN or Inf (an empty region's F6, a cut cell's phi_voronoi): VTK's ASCII
// parser stops at "nan" and then reads 0 points, so such an array is written inline binary
// (base64 of a UInt64 byte count and the little-endian doubles), which VTK reads as NaN exactly.
// Use the Point Gaussian representation with "Scale by array = radius" (and scale factor 1) to see
// spheres of the true size.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <openssl/evp.h>

#include "gx/errors.hpp"
#include "gx/formats.hpp"
#include "gx/text_scan.hpp"

namespace gx {
namespace {

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

template <class Fn>
void data_array(text::TextOut& out, const char* type, const std::string& name, int components, std::size_t count,
                Fn value_text) {
  std::string s = "        <DataArray type=\"" + std::string(type) + "\" Name=\"" + xml_escape(name) + "\"";
  if (components > 1) s += " NumberOfComponents=\"" + std::to_string(components) + "\"";
  s += " format=\"ascii\">\n";
  out << s;
  s.clear();
  for (std::size_t i = 0; i < count; ++i) {
    s += (i % 6 == 0) ? "          " : " ";
    s += value_text(i);
    if (i % 6 == 5 || i + 1 == count) s += "\n";
    if (s.size() > (1u << 16)) {
      out << s;
      s.clear();
    }
  }
  out << s;
  out << "        </DataArray>\n";
}

// Base64 of [UInt64 byte count][doubles, little endian]: VTK's uncompressed inline binary.
std::string base64_block(const std::vector<double>& v) {
  static_assert(sizeof(double) == 8, "IEEE doubles");
  const uint64_t bytes = v.size() * sizeof(double);
  std::string raw(sizeof bytes + bytes, '\0');
  std::memcpy(raw.data(), &bytes, sizeof bytes);
  if (bytes) std::memcpy(raw.data() + sizeof bytes, v.data(), bytes);
  std::string b64(4 * ((raw.size() + 2) / 3) + 1, '\0');
  const int len = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(b64.data()),
                                  reinterpret_cast<const unsigned char*>(raw.data()), static_cast<int>(raw.size()));
  b64.resize(static_cast<std::size_t>(len));
  return b64;
}

// A Float64 array: ASCII when every value is finite, else inline binary (see the file comment).
// `extra` holds further attributes (NumberOfTuples for field data); `indent` the element's indent.
template <class Fn>
void float64_array(text::TextOut& out, const std::string& name, int components, std::size_t count, Fn value,
                   const std::string& extra = "", const char* indent = "        ") {
  bool finite = true;
  for (std::size_t i = 0; i < count && finite; ++i) finite = std::isfinite(value(i));
  if (finite && extra.empty()) {
    data_array(out, "Float64", name, components, count, [&](std::size_t i) { return text::format_double(value(i)); });
    return;
  }
  std::string s = std::string(indent) + "<DataArray type=\"Float64\" Name=\"" + xml_escape(name) + "\"";
  if (components > 1) s += " NumberOfComponents=\"" + std::to_string(components) + "\"";
  s += extra;
  if (finite) {
    s += " format=\"ascii\">";
    for (std::size_t i = 0; i < count; ++i) s += (i ? " " : "") + text::format_double(value(i));
  } else {
    std::vector<double> v(count);
    for (std::size_t i = 0; i < count; ++i) v[i] = value(i);
    s += " format=\"binary\">" + base64_block(v);
  }
  out << s + "</DataArray>\n";
}

void check_sizes(const Packing& p, const std::string& path) {
  const std::size_t n = p.size();
  auto bad = [&](const std::string& what) { throw Error("write_vtp: " + what + " has the wrong size (" + path + ")"); };
  if (p.radius.size() != n) bad("radius");
  if (p.id.size() != n) bad("id");
  if (!p.velocity.empty() && p.velocity.size() != n) bad("velocity");
  if (!p.flags.empty() && p.flags.size() != n) bad("flags");
  for (const auto& [name, v] : p.fields)
    if (v.size() != n) bad("field " + name);
  for (const auto& [name, v] : p.int_fields)
    if (v.size() != n) bad("field " + name);
}

void write_vtp_to(text::TextOut& out, const Packing& p) {
  const std::size_t n = p.size();
  out << "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
         "  <PolyData>\n"
         "    <FieldData>\n";
  auto field_scalar = [&](const std::string& name, double value) {
    float64_array(out, name, 1, 1, [&](std::size_t) { return value; }, " NumberOfTuples=\"1\"", "      ");
  };
  field_scalar("TimeValue", p.time);
  out << "      <DataArray type=\"Int64\" Name=\"step\" NumberOfTuples=\"1\" format=\"ascii\">" +
             std::to_string(p.step) + "</DataArray>\n";
  for (const auto& [name, v] : p.observables) field_scalar(name, v);
  out << "    </FieldData>\n";
  out << "    <Piece NumberOfPoints=\"" + std::to_string(n) + "\" NumberOfVerts=\"" + std::to_string(n) +
             "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
  out << "      <PointData Scalars=\"radius\"" + std::string(p.has_velocity() ? " Vectors=\"velocity\"" : "") + ">\n";
  float64_array(out, "radius", 1, n, [&](std::size_t i) { return p.radius[i]; });
  data_array(out, "Int64", "id", 1, n, [&](std::size_t i) { return std::to_string(p.id[i]); });
  if (p.has_velocity())
    float64_array(out, "velocity", 3, 3 * n, [&](std::size_t k) { return p.velocity[k / 3][static_cast<int>(k % 3)]; });
  if (!p.flags.empty())
    data_array(out, "UInt32", "flags", 1, n, [&](std::size_t i) { return std::to_string(p.flags[i]); });
  // (Named copies of the references: C++17 lambdas may not capture structured bindings.)
  for (const auto& kv : p.fields) {
    const std::vector<double>& v = kv.second;
    float64_array(out, kv.first, 1, n, [&](std::size_t i) { return v[i]; });
  }
  for (const auto& kv : p.int_fields) {
    const std::vector<int32_t>& v = kv.second;
    data_array(out, "Int32", kv.first, 1, n, [&](std::size_t i) { return std::to_string(v[i]); });
  }
  out << "      </PointData>\n      <Points>\n";
  float64_array(out, "Points", 3, 3 * n, [&](std::size_t k) { return p.position[k / 3][static_cast<int>(k % 3)]; });
  out << "      </Points>\n      <Verts>\n";
  data_array(out, "Int64", "connectivity", 1, n, [&](std::size_t i) { return std::to_string(i); });
  data_array(out, "Int64", "offsets", 1, n, [&](std::size_t i) { return std::to_string(i + 1); });
  out << "      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
}

}  // namespace

void write_vtp(const std::string& path, const Packing& frame) {
  check_sizes(frame, path);
  text::TextOut out(path);
  write_vtp_to(out, frame);
  out.commit();
}

void write_pvd(const std::string& path, const Trajectory& trajectory) {
  namespace fs = std::filesystem;
  if (trajectory.frames.empty()) throw Error("write_pvd: no frames to write to " + path);
  const fs::path pvd(path);
  const std::string stem = pvd.stem().string();
  const std::size_t t = trajectory.frames.size();
  int digits = 4;
  for (std::size_t m = 10000; m <= t - 1 && digits < 12; m *= 10) ++digits;
  const bool use_time = std::any_of(trajectory.frames.begin(), trajectory.frames.end(),
                                    [](const Packing& p) { return p.time != 0; });
  // Every VTP is written to its temporary first; all are renamed only when all were written, the
  // collection last, so a failure leaves no partial set under the final names.
  std::vector<std::unique_ptr<text::TextOut>> files;
  std::string collection =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "  <Collection>\n";
  for (std::size_t k = 0; k < t; ++k) {
    char num[32];
    std::snprintf(num, sizeof(num), "%0*zu", digits, k);
    const std::string name = stem + "_" + num + ".vtp";
    const fs::path file = pvd.parent_path() / name;
    const Packing& p = trajectory.frames[k];
    check_sizes(p, file.string());
    auto out = std::make_unique<text::TextOut>(file.string());
    write_vtp_to(*out, p);
    out->close();
    files.push_back(std::move(out));
    const std::string ts = use_time ? text::format_double(p.time) : std::to_string(p.step);
    collection += "    <DataSet timestep=\"" + ts + "\" group=\"\" part=\"0\" file=\"" + xml_escape(name) + "\"/>\n";
  }
  collection += "  </Collection>\n</VTKFile>\n";
  text::TextOut out(path);
  out << collection;
  out.close();
  for (auto& f : files) f->commit();
  out.commit();
}

}  // namespace gx
