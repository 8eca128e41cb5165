#include "echoslice/io/survey/survey_manifest.hpp"

#include <sstream>

#include <fmt/format.h>

#include "metadata_table.hpp"
#include "toml_support.hpp"

namespace echoslice::io {

Result<SurveyManifest> read_survey_manifest(const std::filesystem::path& survey_dir,
                                            std::vector<std::string>& warnings) {
  const std::filesystem::path file = survey_dir / "survey.toml";
  auto parsed = detail::parse_toml_file(file);
  if (!parsed) {
    return Error{parsed.error().message + " (a survey directory holds survey.toml and scans/)"};
  }
  const toml::table& table = parsed.value();
  detail::warn_unknown_keys(
      table, {"format_version", "name", "description", "geometry", "metadata", "source"}, file,
      "survey.toml", warnings);
  SurveyManifest manifest;
  manifest.path = file;
  if (const toml::node* version = table.get("format_version")) {
    const auto value = version->value_exact<std::int64_t>();
    if (!version->is_integer() || *value < 1 || *value > kSurveyFormatVersion) {
      return Error{fmt::format("{}format_version is {} (this build reads versions 1..{})",
                               detail::location(file, detail::line_of(*version)),
                               version->is_integer() ? fmt::format("{}", *value) : "not an integer",
                               kSurveyFormatVersion)};
    }
    manifest.format_version = static_cast<int>(*value);
  }
  for (auto [key, target] :
       {std::pair{"name", &manifest.name}, std::pair{"description", &manifest.description}}) {
    if (const toml::node* node = table.get(key)) {
      if (!node->is_string()) {
        return Error{fmt::format("{}{} must be a string",
                                 detail::location(file, detail::line_of(*node)), key)};
      }
      *target = node->value<std::string>().value();
    }
  }
  if (const toml::node* node = table.get("geometry")) {
    if (!node->is_table()) {
      return Error{fmt::format("{}geometry must be a table ([geometry])",
                               detail::location(file, detail::line_of(*node)))};
    }
    auto geometry =
        detail::parse_geometry(*node->as_table(), file, manifest.geometry_lines, warnings);
    if (!geometry) return geometry.error();
    manifest.default_geometry = geometry.value();
  }
  if (const toml::node* node = table.get("metadata")) {
    if (!node->is_table()) {
      return Error{fmt::format("{}metadata must be a table ([metadata])",
                               detail::location(file, detail::line_of(*node)))};
    }
    auto metadata = detail::parse_metadata(*node->as_table(), file, warnings);
    if (!metadata) return metadata.error();
    manifest.default_metadata = metadata.value();
  }
  if (const toml::node* node = table.get("source")) {
    if (const toml::table* source = node->as_table()) {
      for (const auto& [key, value] : *source) {
        if (auto text = value.value<std::string>()) {
          manifest.source[std::string(key.str())] = *text;
        } else {
          // Numbers and booleans are kept as their TOML text.
          std::ostringstream text_out;
          value.visit([&](const auto& v) { text_out << v; });
          manifest.source[std::string(key.str())] = text_out.str();
        }
      }
    }
  }
  return manifest;
}

Status write_survey_manifest(const std::filesystem::path& survey_dir,
                             const SurveyManifest& manifest) {
  std::string out = "# echoslice recorded survey (docs/formats.md)\n";
  out += fmt::format("format_version = {}\n", kSurveyFormatVersion);
  out += fmt::format("name = {}\n", detail::toml_string(manifest.name));
  if (!manifest.description.empty()) {
    out += fmt::format("description = {}\n", detail::toml_string(manifest.description));
  }
  if (manifest.default_geometry) {
    out += "\n" + detail::format_geometry(*manifest.default_geometry);
  }
  if (manifest.default_metadata) {
    out += "\n" + detail::format_metadata(*manifest.default_metadata);
  }
  if (!manifest.source.empty()) {
    out += "\n[source]\n";
    for (const auto& [key, value] : manifest.source) {
      const bool bare = !key.empty() && key.find_first_not_of(
                                            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                            "0123456789_-") == std::string::npos;
      out += fmt::format("{} = {}\n", bare ? key : detail::toml_string(key),
                         detail::toml_string(value));
    }
  }
  return detail::write_text_file_atomically(survey_dir / "survey.toml", out);
}

}  // namespace echoslice::io
