#include "transport/log_limiter.hpp"

#include <gtest/gtest.h>

namespace buckrl::transport {
namespace {

// A cut link's flood (450 lines/s from one Cyclone source for 10 s) comes out as one line a
// window, each saying how many it stands for; another source is said at once.
TEST(LogLimiter, AFloodFromOneSourceIsOneLineAWindowWithItsCount) {
  LogLimiter l(5.0);
  int written = 0;
  std::string last;
  for (int k = 0; k < 4500; ++k) {
    const double t = k / 450.0;
    if (auto line = l.admit("ddsi_udp.c:123", "ddsi_udp_conn_write failed", t)) {
      ++written;
      last = *line;
    }
  }
  EXPECT_EQ(written, 2);  // at 0 s and at 5 s
  EXPECT_EQ(last.rfind("[2249 more like this in 5 s] ddsi_udp_conn_write failed", 0), 0u) << last;
  const auto other = l.admit("q_entity.c:9", "something else", 9.0);
  ASSERT_TRUE(other.has_value());
  EXPECT_EQ(*other, "something else");
  EXPECT_FALSE(l.admit("ddsi_udp.c:123", "again", 9.9).has_value());
  const auto later = l.admit("ddsi_udp.c:123", "again", 10.1);
  ASSERT_TRUE(later.has_value());
  EXPECT_NE(later->find("2250 more like this"), std::string::npos) << *later;
}

}  // namespace
}  // namespace buckrl::transport
