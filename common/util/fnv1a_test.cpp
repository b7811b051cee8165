#include "util/fnv1a.hpp"

#include <gtest/gtest.h>

#include <string>

namespace buckrl::util {
namespace {

// The published FNV-1a 64 test vectors.
TEST(Fnv1a64, MatchesTheReferenceVectors) {
  EXPECT_EQ(fnv1a64("", 0), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64("a", 1), 0xaf63dc4c8601ec8cULL);
  const std::string foobar = "foobar";
  EXPECT_EQ(fnv1a64(foobar.data(), foobar.size()), 0x85944171f73967e8ULL);
}

}  // namespace
}  // namespace buckrl::util
