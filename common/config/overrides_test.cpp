#include "config/overrides.hpp"

#include <gtest/gtest.h>

#include "config/toml_reader.hpp"

namespace buckrl::config {
namespace {

TEST(ParseNumberOverride, SplitsKeyAndAWholeNumber) {
  std::pair<std::string, double> o;
  EXPECT_EQ(parse_number_override("vin_v=180", o), "");
  EXPECT_EQ(o.first, "vin_v");
  EXPECT_EQ(o.second, 180.0);
  EXPECT_EQ(parse_number_override("capacitance_f=1.5e-4", o), "");
  EXPECT_EQ(o.second, 1.5e-4);
  EXPECT_NE(parse_number_override("vin_v=abc", o), "");
  EXPECT_NE(parse_number_override("vin_v=180V", o), "");
  EXPECT_NE(parse_number_override("vin_v=", o), "");
  EXPECT_NE(parse_number_override("vin_v", o), "");
  EXPECT_NE(parse_number_override("=1", o), "");
}

TEST(ApplyOverride, TypesTheValueAndNeverReadsPartOfIt) {
  toml::table doc;
  apply_override(doc, "train.batch_size=256");
  apply_override(doc, "dqn.lr=1e-4");
  apply_override(doc, "dqn.double_dqn=false");
  apply_override(doc, "network.hidden=[4, 8]");
  apply_override(doc, "network.kind=mlp");
  apply_override(doc, "run.seed=-3");
  EXPECT_EQ(doc["train"]["batch_size"].value<std::int64_t>(), 256);
  EXPECT_EQ(doc["dqn"]["lr"].value<double>(), 1e-4);
  EXPECT_EQ(doc["dqn"]["double_dqn"].value<bool>(), false);
  EXPECT_EQ(doc["network"]["hidden"].as_array()->size(), 2u);
  EXPECT_EQ(doc["network"]["kind"].value<std::string>(), "mlp");
  EXPECT_EQ(doc["run"]["seed"].value<std::int64_t>(), -3);
  // "1-2" and "-" are not integers: they stay strings, which the typed reader then refuses,
  // instead of becoming 1 or an uncaught exception.
  apply_override(doc, "train.batch_size=1-2");
  EXPECT_EQ(doc["train"]["batch_size"].value<std::string>(), "1-2");
  apply_override(doc, "train.batch_size=-");
  EXPECT_EQ(doc["train"]["batch_size"].value<std::string>(), "-");
}

TEST(ApplyOverride, RefusesMalformedOverridesNamingThem) {
  toml::table doc;
  doc.insert("scalar", 1);
  for (const char* bad : {"nodot=1", "train.batch_size", ".key=1", "train.=1", "=1"}) {
    try {
      apply_override(doc, bad);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(apply_override(doc, "scalar.key=1"), ConfigError);  // not a table
  EXPECT_THROW(apply_override(doc, "network.hidden=[4,"), ConfigError);
}

}  // namespace
}  // namespace buckrl::config
