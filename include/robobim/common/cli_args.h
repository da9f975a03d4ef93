// Command-line parsing shared by the RoboBIM tools (issue 12): one walk over
// argv with "--flag VALUE" options, and comma-separated number lists. The
// tools keep their own option tables (an if/else chain over args.is(...)),
// only the walking, the "needs a value" / "unknown argument" errors and the
// number parsing live here. Errors are std::invalid_argument, which the
// tools report as usage errors. Header-only and ROS-free.
//
//   for (cli::Args args(argc, argv); args.next();) {
//     if (args.help()) { usage(std::cout); return 0; }
//     else if (args.is("--input")) input = args.value();
//     else if (args.is("--area")) area = args.number();
//     else args.unknown();
//   }
#pragma once

#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace robobim {
namespace cli {

// "A,B,C" -> {A, B, C}. Every item must be a whole number literal (strtod);
// throws "<what>: 'ITEM' is not a number" or "<what>: empty list".
inline std::vector<double> parseList(const std::string& s, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0')
      throw std::invalid_argument(what + ": '" + item + "' is not a number");
    out.push_back(v);
  }
  if (out.empty()) throw std::invalid_argument(what + ": empty list");
  return out;
}

// Exactly one number (parseList's rules).
inline double parseNumber(const std::string& s, const std::string& what) {
  const auto v = parseList(s, what);
  if (v.size() != 1) throw std::invalid_argument(what + ": expected one number, got '" + s + "'");
  return v[0];
}

// Walks argv[1..argc-1]; the current argument is arg(), value() consumes the
// one after it.
class Args {
 public:
  Args(int argc, char** argv) : argc_(argc), argv_(argv) {}

  // Moves to the next argument; false when there is none left.
  bool next() {
    if (i_ + 1 >= argc_) return false;
    arg_ = argv_[++i_];
    return true;
  }
  const std::string& arg() const { return arg_; }
  bool is(const char* name) const { return arg_ == name; }
  bool help() const { return arg_ == "-h" || arg_ == "--help"; }

  // The value following the current option; throws "<option> needs a value".
  std::string value() {
    if (i_ + 1 >= argc_) throw std::invalid_argument(arg_ + " needs a value");
    return argv_[++i_];
  }
  double number() { return parseNumber(value(), arg_); }
  std::vector<double> list() { return parseList(value(), arg_); }

  // Throws "unknown argument 'ARG'" followed by `suffix`.
  [[noreturn]] void unknown(const std::string& suffix = "") const {
    throw std::invalid_argument("unknown argument '" + arg_ + "'" + suffix);
  }

 private:
  int argc_;
  char** argv_;
  int i_ = 0;
  std::string arg_;
};

}  // namespace cli
}  // namespace robobim
