#include "controllers/registry.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "config/toml_reader.hpp"
#include "eval/runner.hpp"

namespace buckrl::controllers {
namespace {

eval::Scenario scenario() { return eval::load_scenario("paper-900w"); }

TEST(Registry, BaselinesAndOpenLoopAreMadeByName) {
  const eval::Scenario s = scenario();
  for (const char* spec : {"pi", "pi-tuned", "pi-tuned-wide", "pi-tuned-mcu", "smc", "duty:0.5"}) {
    auto c = make_controller(spec, s);
    ASSERT_NE(c, nullptr) << spec;
    c->reset();
    const double d = c->update({0.0, 100.0, 3.0, 200.0});
    EXPECT_GE(d, 0.0) << spec;
    EXPECT_LE(d, 1.0) << spec;
  }
  auto open_loop = make_controller("duty:0.25", s);
  open_loop->reset();
  EXPECT_DOUBLE_EQ(open_loop->update({0.0, 50.0, 1.0, 200.0}), 0.25);
}

TEST(Registry, MalformedSpecsAreRefusedNamingTheSpecAndTheForms) {
  const eval::Scenario s = scenario();
  struct Case {
    const char* spec;
    const char* says;
  };
  for (const Case& c : {Case{"lqr", "expected pi"}, Case{"duty:1.5", "in [0, 1]"},
                        Case{"duty:", "in [0, 1]"}, Case{"hold:x:ckpt", "ACTION an index"},
                        Case{"hold:-1:ckpt", "ACTION an index"}, Case{"pi:", "pi:FILE"}}) {
    try {
      (void)make_controller(c.spec, s);
      ADD_FAILURE() << c.spec << " was accepted";
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(c.spec), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << e.what();
    }
  }
}

TEST(Registry, EveryKindIsListedOnce) {
  std::vector<std::string> forms;
  for (const Kind& k : kinds()) {
    EXPECT_FALSE(k.what.empty()) << k.form;
    forms.push_back(k.form);
  }
  std::sort(forms.begin(), forms.end());
  EXPECT_EQ(std::adjacent_find(forms.begin(), forms.end()), forms.end());
  EXPECT_EQ(kinds().size(), 9u);
}

}  // namespace
}  // namespace buckrl::controllers
