# Warnings live on one INTERFACE target that every nearfield target links privately.
add_library(nfp_warnings INTERFACE)
target_compile_options(nfp_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  # -Wno-sign-conversion: sizes are size_t and indices int throughout the grid code;
  # every narrowing of a size is checked explicitly instead.
  -Wno-missing-field-initializers
  # -Wno-restrict: GCC 12 reports a false overlap inside std::string's
  # operator+ once inlined at -O3 (GCC bug 105329).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
  # -Wno-missing-field-initializers: GCC 12 warns on designated initializers
  # (ErrorInfo{.field = ..., .rule = ...}) that leave members at their defaults on purpose.
  $<$<BOOL:${NFP_WERROR}>:-Werror>)
