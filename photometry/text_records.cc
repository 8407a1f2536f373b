#include "text_records.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "nfp/core/error.h"

namespace nfp::photometry {

std::vector<TextLine> SplitLines(const std::string& text, const std::string& name, size_t max_line) {
  std::vector<TextLine> lines;
  size_t start = 0, number = 1;
  while (start < text.size()) {
    size_t end = start;
    while (end < text.size() && text[end] != '\r' && text[end] != '\n') {
      if (text[end] == '\0') FailAt(name, number, "text", "", "NUL byte: not a text file");
      ++end;
    }
    if (end - start > max_line)
      FailAt(name, number, "line length", std::to_string(end - start),
             "longer than " + std::to_string(max_line) + " characters");
    lines.push_back({number, text.substr(start, end - start)});
    if (end < text.size() && text[end] == '\r' && end + 1 < text.size() && text[end + 1] == '\n') ++end;
    start = end + 1;
    ++number;
  }
  return lines;
}

std::string Trim(const std::string& s) {
  const char* space = " \t\f\v";
  const size_t a = s.find_first_not_of(space);
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(space);
  return s.substr(a, b - a + 1);
}

void FailAt(const std::string& file, size_t line, const std::string& field, const std::string& value,
            const std::string& rule) {
  ErrorInfo info;
  info.file = file;
  info.line = static_cast<int>(line);
  info.field = field;
  info.value = value.size() > 40 ? value.substr(0, 40) + "..." : value;
  info.rule = rule;
  throw Error(info);
}

bool ParseNumber(const std::string& text, bool decimal_comma, double* value) {
  std::string s = Trim(text);
  if (s.empty() || s.size() > 64) return false;
  for (char& c : s) {
    if (decimal_comma && c == ',') c = '.';
    const bool ok = (c >= '0' && c <= '9') || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E';
    if (!ok) return false;  // no "inf", "nan", hex or locale surprises
  }
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v)) return false;
  *value = v;
  return true;
}

Tokens::Tokens(const std::vector<TextLine>& lines, size_t first, const std::string& name) : name_(name) {
  for (size_t i = first; i < lines.size(); ++i) {
    const std::string& t = lines[i].text;
    size_t a = 0;
    while (a < t.size()) {
      while (a < t.size() && (t[a] == ' ' || t[a] == '\t' || t[a] == ',')) ++a;
      size_t b = a;
      while (b < t.size() && t[b] != ' ' && t[b] != '\t' && t[b] != ',') ++b;
      if (b > a) tokens_.push_back({lines[i].number, t.substr(a, b - a)});
      a = b;
    }
  }
  last_line_ = lines.empty() ? 1 : lines.back().number;
}

double Tokens::Number(const std::string& field) {
  if (next_ == tokens_.size()) FailAt(name_, last_line_, field, "", "the file ends before this value");
  const Token& token = tokens_[next_++];
  last_line_ = token.line;
  last_text_ = token.text;
  double v = 0.0;
  if (!ParseNumber(token.text, false, &v)) FailAt(name_, token.line, field, token.text, "not a finite number");
  return v;
}

long Tokens::Integer(const std::string& field, long lo, long hi) {
  const double v = Number(field);
  if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi))
    FailLast(field, "must be a whole number from " + std::to_string(lo) + " to " + std::to_string(hi));
  return static_cast<long>(v);
}

void Tokens::FailLast(const std::string& field, const std::string& rule) const {
  FailAt(name_, last_line_, field, last_text_, rule);
}

void Tokens::ExpectEnd() const {
  if (next_ != tokens_.size())
    FailAt(name_, tokens_[next_].line, "end of data", tokens_[next_].text,
           "values after the last candela value (" + std::to_string(tokens_.size() - next_) + " more)");
}

void CheckAscending(const std::vector<double>& values, const std::string& field, const Tokens& tokens) {
  for (size_t i = 1; i < values.size(); ++i)
    if (!(values[i] > values[i - 1])) tokens.FailLast(field, "must strictly ascend (value " + std::to_string(i + 1) + ")");
}

}  // namespace nfp::photometry
