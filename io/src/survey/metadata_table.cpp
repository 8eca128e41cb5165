#include "metadata_table.hpp"

#include <cmath>

#include <fmt/format.h>

#include "toml_support.hpp"

namespace echoslice::io::detail {

namespace {

constexpr const char* kModalities = R"("sonar", "ultrasound", "other" or "unknown")";
constexpr const char* kQuantities = R"("Sv", "TS" or "amplitude")";

// The string at `key`, or an error naming the key, its line and what it is instead.
Result<std::string> string_at(const toml::node& node, const std::filesystem::path& file,
                              std::string_view field, std::string_view accepted) {
  if (!node.is_string()) {
    return Error{fmt::format("{}{} is {} (must be a string: {})", location(file, line_of(node)),
                             field, toml_type_name(node), accepted)};
  }
  return node.value<std::string>().value();
}

}  // namespace

Result<ScanMetadata> parse_metadata(const toml::table& table, const std::filesystem::path& file,
                                    std::vector<std::string>& warnings) {
  warn_unknown_keys(table, {"modality", "db_quantity", "db_range"}, file, "[metadata]", warnings);
  ScanMetadata metadata;
  if (const toml::node* node = table.get("modality")) {
    auto text = string_at(*node, file, "metadata.modality", kModalities);
    if (!text) return text.error();
    const std::optional<Modality> modality = parse_modality(text.value());
    if (!modality) {
      return Error{fmt::format("{}metadata.modality is {} (must be {})",
                               location(file, line_of(*node)), toml_string(text.value()),
                               kModalities)};
    }
    metadata.modality = *modality;
  }
  const toml::node* quantity_node = table.get("db_quantity");
  if (!table.contains("db_range")) {
    if (quantity_node != nullptr) {
      return Error{
          fmt::format("{}metadata.db_quantity needs metadata.db_range = [dB at intensity 0, dB at "
                      "intensity 1]",
                      location(file, line_of(*quantity_node)))};
    }
    return metadata;
  }
  DbScale db;
  if (quantity_node != nullptr) {
    auto text = string_at(*quantity_node, file, "metadata.db_quantity", kQuantities);
    if (!text) return text.error();
    const std::optional<DbQuantity> quantity = parse_db_quantity(text.value());
    if (!quantity) {
      return Error{fmt::format("{}metadata.db_quantity is {} (must be {}; case matters)",
                               location(file, line_of(*quantity_node)), toml_string(text.value()),
                               kQuantities)};
    }
    db.quantity = *quantity;
  }
  constexpr std::string_view kRange =
      "2 finite, different numbers: the dB of intensity 0 and of intensity 1";
  auto range = number_array(table, "db_range", file, "metadata.db_range", 2, kRange);
  if (!range) return range.error();
  db.at_zero_db = range.value()[0];
  db.at_one_db = range.value()[1];
  if (!std::isfinite(db.at_zero_db) || !std::isfinite(db.at_one_db) ||
      db.at_zero_db == db.at_one_db) {
    return Error{fmt::format("{}metadata.db_range is [{}, {}] (must be {})",
                             location(file, line_of(table.get("db_range"))), db.at_zero_db,
                             db.at_one_db, kRange)};
  }
  metadata.db = db;
  return metadata;
}

std::string format_metadata(const ScanMetadata& metadata) {
  std::string out = "[metadata]\n";
  out += fmt::format("modality = {}\n", toml_string(to_string(metadata.modality)));
  if (metadata.db) {
    out += fmt::format("db_quantity = {}\n", toml_string(to_string(metadata.db->quantity)));
    out += fmt::format("db_range = [{}, {}]  # dB at intensity 0 and 1\n",
                       toml_float(metadata.db->at_zero_db), toml_float(metadata.db->at_one_db));
  }
  return out;
}

}  // namespace echoslice::io::detail
