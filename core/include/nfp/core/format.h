// Numbers in words, for logs, summaries and reports: one formatter, so that a
// figure reads the same in log.txt, the printed summary and report.html.
#pragma once

#include <string>

namespace nfp {

// `x` with `digits` decimals, as printf's "%.*f" writes it ("nan", "inf" as printf).
std::string Fixed(double x, int digits);

// A fraction as a percentage with two decimals: 0.1234 -> "12.34 %".
std::string Percent(double fraction);

}  // namespace nfp
