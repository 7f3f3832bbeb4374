#include "convert.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace quadsmc::python {

namespace {

std::string FloatText(double v) {
  if (v != v) return ".nan";
  if (v == std::numeric_limits<double>::infinity()) return ".inf";
  if (v == -std::numeric_limits<double>::infinity()) return "-.inf";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  std::string s = b;
  // "1" would read back as an integer; the parsers accept both, but keep the type visible.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

py::object PlainScalar(const std::string& s) {
  if (s.empty() || s == "~" || s == "null" || s == "Null" || s == "NULL") return py::none();
  if (s == "true" || s == "True" || s == "TRUE") return py::bool_(true);
  if (s == "false" || s == "False" || s == "FALSE") return py::bool_(false);
  const char* c = s.c_str();
  char* end = nullptr;
  errno = 0;
  const long long i = std::strtoll(c, &end, 10);
  if (errno == 0 && end != c && *end == '\0') return py::int_(i);
  if (s == ".inf" || s == "+.inf") return py::float_(std::numeric_limits<double>::infinity());
  if (s == "-.inf") return py::float_(-std::numeric_limits<double>::infinity());
  if (s == ".nan") return py::float_(std::numeric_limits<double>::quiet_NaN());
  errno = 0;
  const double d = std::strtod(c, &end);
  if (errno == 0 && end != c && *end == '\0') return py::float_(d);
  return py::str(s);
}

}  // namespace

YAML::Node ToYaml(py::handle obj) {
  if (obj.is_none()) return YAML::Node(YAML::NodeType::Null);
  if (py::isinstance<py::dict>(obj)) {
    YAML::Node map(YAML::NodeType::Map);
    for (const auto& [k, v] : py::reinterpret_borrow<py::dict>(obj)) map[py::str(k).cast<std::string>()] = ToYaml(v);
    return map;
  }
  if (py::isinstance<py::bool_>(obj)) return YAML::Node(obj.cast<bool>() ? "true" : "false");
  if (py::isinstance<py::str>(obj)) return YAML::Node(obj.cast<std::string>());
  if (py::hasattr(obj, "tolist") && !py::isinstance<py::int_>(obj) && !py::isinstance<py::float_>(obj)) {
    return ToYaml(obj.attr("tolist")());  // numpy arrays and scalars
  }
  if (py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)) {
    YAML::Node seq(YAML::NodeType::Sequence);
    for (py::handle v : obj) seq.push_back(ToYaml(v));
    return seq;
  }
  if (py::isinstance<py::int_>(obj)) return YAML::Node(py::str(obj).cast<std::string>());
  if (py::isinstance<py::float_>(obj)) return YAML::Node(FloatText(obj.cast<double>()));
  throw py::type_error("cannot pass a " + py::str(py::type::of(obj).attr("__name__")).cast<std::string>() +
                       " as YAML (use dict, list, str, int, float, bool or None)");
}

py::object FromYaml(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: {
      py::dict d;
      for (const auto& kv : node) d[py::str(kv.first.as<std::string>())] = FromYaml(kv.second);
      return d;
    }
    case YAML::NodeType::Sequence: {
      py::list l;
      for (const auto& v : node) l.append(FromYaml(v));
      return l;
    }
    case YAML::NodeType::Scalar:
      // Tag "!" marks a quoted scalar: a string whatever it looks like.
      if (node.Tag() == "!") return py::str(node.Scalar());
      return PlainScalar(node.Scalar());
    default:
      return py::none();
  }
}

py::object FromJson(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (const auto& [k, v] : j.items()) d[py::str(k)] = FromJson(v);
      return d;
    }
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& v : j) l.append(FromJson(v));
      return l;
    }
    case nlohmann::json::value_t::string:
      return py::str(j.get<std::string>());
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.get<long long>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.get<unsigned long long>());
    case nlohmann::json::value_t::number_float:
      return py::float_(j.get<double>());
    default:
      return py::none();
  }
}

std::string YamlText(const YAML::Node& node) {
  YAML::Emitter out;
  out << node;
  return std::string(out.c_str()) + "\n";
}

}  // namespace quadsmc::python
