// libFuzzer entry point; MILLPBM_FUZZ_TARGET names the function of fuzz_targets.h (set by CMake).
#include "tests/fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)millpbm::fuzz::MILLPBM_FUZZ_TARGET(data, size);
  return 0;
}
