#pragma once
/// Zeroed memory for large random-access blocks (replay rows, sum tree), aligned to 2 MiB and
/// advised for transparent huge pages: a sampled batch touches hundreds of random pages, and
/// with 4 KiB pages nearly every touch is also a TLB miss.

#include <cstddef>
#include <memory>

namespace buckrl::rl {

struct FreeDeleter {
  void operator()(void* p) const;
};

/// Throws std::bad_alloc. Huge pages are a hint; without them this is plain aligned memory.
std::unique_ptr<void, FreeDeleter> allocate_zeroed_huge(std::size_t bytes);

}  // namespace buckrl::rl
