// Line and number reading shared by the IES and EULUMDAT readers: every
// number is parsed whole (no trailing characters), finite, and every error
// names the file, the 1-based line and the field.
#pragma once

#include <string>
#include <vector>

namespace nfp::photometry {

struct TextLine {
  size_t number = 0;  // 1-based
  std::string text;   // without its line end
};

// Splits on CR LF, LF or CR. Throws for NUL bytes and lines longer than
// `max_line` characters.
std::vector<TextLine> SplitLines(const std::string& text, const std::string& name, size_t max_line);
std::string Trim(const std::string& s);
[[noreturn]] void FailAt(const std::string& file, size_t line, const std::string& field, const std::string& value,
                         const std::string& rule);

// A decimal number, the whole of `text` (after trimming); `decimal_comma`
// also accepts ',' as the decimal separator. False if it is not one or not
// finite.
bool ParseNumber(const std::string& text, bool decimal_comma, double* value);

// The numbers of lines [first, end), separated by spaces, tabs or commas.
class Tokens {
 public:
  Tokens(const std::vector<TextLine>& lines, size_t first, const std::string& name);
  double Number(const std::string& field);
  long Integer(const std::string& field, long lo, long hi);
  size_t remaining() const { return tokens_.size() - next_; }
  [[noreturn]] void FailLast(const std::string& field, const std::string& rule) const;
  void ExpectEnd() const;

 private:
  struct Token {
    size_t line;
    std::string text;
  };
  std::vector<Token> tokens_;
  size_t next_ = 0;
  size_t last_line_ = 0;
  std::string last_text_;
  std::string name_;
};

// Throws (at the last token) unless `values` strictly ascend.
void CheckAscending(const std::vector<double>& values, const std::string& field, const Tokens& tokens);

}  // namespace nfp::photometry
