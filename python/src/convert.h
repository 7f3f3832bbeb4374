// Conversions between Python objects and the YAML/JSON trees the library parses and writes.
#pragma once

#include <string>

#include <pybind11/pybind11.h>
#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

namespace quadsmc::python {

namespace py = pybind11;

/// A Python dict/list/scalar as a YAML tree (for the library's strict parsers). Floats keep all 17
/// significant digits; numpy arrays and scalars become lists and numbers.
YAML::Node ToYaml(py::handle obj);

/// A YAML tree as Python objects: maps -> dict, sequences -> list, plain scalars -> bool/int/float/None
/// when they read as one, else str (quoted scalars stay str).
py::object FromYaml(const YAML::Node& node);

/// A JSON tree as Python objects.
py::object FromJson(const nlohmann::json& j);

/// YAML text of a tree (block style), as a file holding it would read.
std::string YamlText(const YAML::Node& node);

}  // namespace quadsmc::python
