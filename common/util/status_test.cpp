#include "util/status.hpp"

#include <gtest/gtest.h>

namespace buckrl {
namespace {

TEST(Status, OkByDefaultAndAnErrorCarriesItsMessage) {
  const Status ok;
  EXPECT_TRUE(ok.ok());
  EXPECT_EQ(ok.message(), "");
  const Status e = Status::error("kvp must be > 0");
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(e.message(), "kvp must be > 0");
}

TEST(Status, AnErrorAlwaysSaysSomething) {
  const Status e = Status::error("");
  EXPECT_FALSE(e.ok());
  EXPECT_FALSE(e.message().empty());
}

TEST(Status, APrefixKeepsOkOk) {
  EXPECT_TRUE(Status().prefixed("replay: ").ok());
  EXPECT_EQ(Status::error("full").prefixed("replay: ").message(), "replay: full");
}

}  // namespace
}  // namespace buckrl
