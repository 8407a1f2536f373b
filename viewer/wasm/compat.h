// Force-included in the WebAssembly build only: Debian 12's emscripten
// (3.1.6) ships a libc++ without std::bit_cast, which the codec uses; clang's
// builtin is what later libc++ versions define it with.
#pragma once
#include <bit>
#include <type_traits>
#ifndef __cpp_lib_bit_cast
namespace std {
template <class To, class From>
  requires(sizeof(To) == sizeof(From) && is_trivially_copyable_v<To> && is_trivially_copyable_v<From>)
constexpr To bit_cast(const From& from) noexcept {
  return __builtin_bit_cast(To, from);
}
}  // namespace std
#endif
