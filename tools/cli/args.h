#pragma once
// A small command-line parser shared by the gim subcommands: positional arguments, `--flag`,
// `--key VALUE` / `--key=VALUE`, typed accessors that throw gim::Error(InvalidArgument) with the
// option's name, and a check that every option given was understood.
#include <charconv>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"

namespace gim::cli {

class Args {
public:
  // `valued` lists the options that take a value; any other `--x` is a flag.
  Args(int argc, char** argv, std::set<std::string> valued) : valued_(std::move(valued)) {
    for (int i = 0; i < argc; ++i) {
      std::string a = argv[i];
      if (a == "-h") a = "--help";
      if (a == "-o") a = "--output";
      if (a.size() > 2 && a.rfind("--", 0) == 0) {
        std::string key = a.substr(2), value;
        const size_t eq = key.find('=');
        const bool inlineValue = eq != std::string::npos;
        if (inlineValue) {
          value = key.substr(eq + 1);
          key = key.substr(0, eq);
        }
        if (valued_.count(key)) {
          if (!inlineValue) {
            if (i + 1 >= argc) throw Error(ErrorKind::InvalidArgument, "option --" + key + " needs a value");
            value = argv[++i];
          }
          options_[key] = value;
        } else {
          if (inlineValue) throw Error(ErrorKind::InvalidArgument, "option --" + key + " takes no value");
          flags_.insert(key);
        }
      } else {
        positional_.push_back(a);
      }
    }
  }

  bool flag(const std::string& name) {
    used_.insert(name);
    return flags_.count(name) != 0;
  }
  bool has(const std::string& name) const { return options_.count(name) != 0; }
  std::string str(const std::string& name, const std::string& fallback = "") {
    used_.insert(name);
    auto it = options_.find(name);
    return it == options_.end() ? fallback : it->second;
  }
  int integer(const std::string& name, int fallback) { return number(name, fallback, "an integer"); }
  double real(const std::string& name, double fallback) { return number(name, fallback, "a number"); }
  const std::vector<std::string>& positional() const { return positional_; }

  // Throws on an option that no accessor asked about, or a wrong number of positionals.
  void finish(size_t minPositional, size_t maxPositional, const std::string& usage) {
    for (const std::string& f : flags_)
      if (!used_.count(f)) throw Error(ErrorKind::InvalidArgument, "unknown option --" + f + " (usage: " + usage + ")");
    for (const auto& [k, v] : options_)
      if (!used_.count(k)) throw Error(ErrorKind::InvalidArgument, "unknown option --" + k + " (usage: " + usage + ")");
    if (positional_.size() < minPositional || positional_.size() > maxPositional)
      throw Error(ErrorKind::InvalidArgument, "usage: " + usage);
  }

private:
  template <class T>
  T number(const std::string& name, T fallback, const char* what) {
    used_.insert(name);
    auto it = options_.find(name);
    if (it == options_.end()) return fallback;
    T v{};
    const char* b = it->second.data();
    const char* e = b + it->second.size();
    auto [p, ec] = std::from_chars(b, e, v);
    if (ec != std::errc() || p != e)
      throw Error(ErrorKind::InvalidArgument, "option --" + name + ": '" + it->second + "' is not " + what);
    return v;
  }

  std::set<std::string> valued_;
  std::map<std::string, std::string> options_;
  std::set<std::string> flags_, used_;
  std::vector<std::string> positional_;
};

}  // namespace gim::cli
