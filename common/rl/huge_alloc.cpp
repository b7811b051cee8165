#include "rl/huge_alloc.hpp"

#include <sys/mman.h>

#include <cstdlib>
#include <cstring>
#include <new>

namespace buckrl::rl {

void FreeDeleter::operator()(void* p) const { std::free(p); }

std::unique_ptr<void, FreeDeleter> allocate_zeroed_huge(std::size_t bytes) {
  constexpr std::size_t kHuge = 2u << 20;
  const std::size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
  void* p = std::aligned_alloc(kHuge, rounded);
  if (!p) throw std::bad_alloc();
  madvise(p, rounded, MADV_HUGEPAGE);  // advice only: failure leaves normal pages
  std::memset(p, 0, rounded);
  return std::unique_ptr<void, FreeDeleter>(p);
}

}  // namespace buckrl::rl
