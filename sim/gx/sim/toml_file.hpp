// A TOML file read whole (toml++), its syntax errors as gx::InputError(path, "description (line
// N)"): the one reader of demsim protocol files (config.cpp) and gx-study study files.
#pragma once
#include <toml++/toml.h>

#include <string>

namespace gx::sim {

toml::table read_toml_file(const std::string& path);

}  // namespace gx::sim
