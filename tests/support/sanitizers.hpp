// Whether this test binary runs under AddressSanitizer (-DVOLMESH_SANITIZE=ON or the fuzz build), for the
// few tests whose premise its allocator and shadow memory change: an address-space cap (RLIMIT_AS), which
// the shadow memory's reservation exceeds, and glibc's mallopt, which its allocator ignores.
#pragma once

namespace test_support {

#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kAddressSanitizer = true;
#else
inline constexpr bool kAddressSanitizer = false;
#endif
#else
inline constexpr bool kAddressSanitizer = false;
#endif

}  // namespace test_support
