#include "stereoloop/controller_options.h"

#include <climits>
#include <cmath>
#include <cstdio>
#include <exception>

#include "stereoloop/error.h"

namespace stereoloop {
namespace option_internal {
namespace {

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Splits "a,b,c" and parses every item; an empty item (",", "1,", "1,,2") is malformed.
template <typename T>
bool ParseList(const std::string& text, std::vector<T>* value) {
  std::vector<T> out;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = text.find(',', begin);
    T item{};
    if (!Parse(text.substr(begin, comma == std::string::npos ? comma : comma - begin), &item)) {
      return false;
    }
    out.push_back(item);
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  *value = std::move(out);
  return true;
}

template <typename T>
std::string RenderList(const std::vector<T>& value) {
  if (value.empty()) return "(empty)";
  std::string out;
  for (const T& v : value) {
    if (!out.empty()) out += ',';
    out += Render(v);
  }
  return out;
}

}  // namespace

bool Parse(const std::string& text, double* value) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v)) return false;
  *value = v;
  return true;
}

bool Parse(const std::string& text, int* value) {
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  if (used == 0 || used != text.size() || v < INT_MIN || v > INT_MAX) return false;
  *value = static_cast<int>(v);
  return true;
}

bool Parse(const std::string& text, bool* value) {
  if (text == "true" || text == "1" || text == "yes" || text == "on") {
    *value = true;
    return true;
  }
  if (text == "false" || text == "0" || text == "no" || text == "off") {
    *value = false;
    return true;
  }
  return false;
}

bool Parse(const std::string& text, std::string* value) {
  *value = text;
  return true;
}

bool Parse(const std::string& text, std::optional<double>* value) {
  double v = 0.0;
  if (!Parse(text, &v)) return false;
  *value = v;
  return true;
}

bool Parse(const std::string& text, std::vector<double>* value) { return ParseList(text, value); }
bool Parse(const std::string& text, std::vector<int>* value) { return ParseList(text, value); }

std::string Render(double value) { return Number(value); }
std::string Render(int value) { return std::to_string(value); }
std::string Render(bool value) { return value ? "true" : "false"; }
std::string Render(const std::string& value) { return value; }
std::string Render(const std::optional<double>& value) {
  return value ? Number(*value) : "(unset)";
}
std::string Render(const std::vector<double>& value) { return RenderList(value); }
std::string Render(const std::vector<int>& value) { return RenderList(value); }

std::string Malformed(const double*) { return "not a number"; }
std::string Malformed(const int*) { return "not an integer"; }
std::string Malformed(const bool*) { return "expected true or false"; }
std::string Malformed(const std::string*) { return "expected a text"; }  // Never malformed.
std::string Malformed(const std::optional<double>*) { return "not a number"; }
std::string Malformed(const std::vector<double>*) {
  return "expected a comma-separated list of numbers";
}
std::string Malformed(const std::vector<int>*) {
  return "expected a comma-separated list of integers";
}

std::string ExpectedOneOf(const std::vector<std::string>& words) {
  std::string out;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (i > 0) out += i + 1 == words.size() ? " or " : ", ";
    out += words[i];
  }
  return "expected " + out;
}

std::string MalformedOr(const std::string& malformed, const std::vector<std::string>& words) {
  // "not a number" -> "a number"; "expected X" -> "X".
  std::string what = malformed;
  if (what.rfind("not ", 0) == 0) what = what.substr(4);
  if (what.rfind("expected ", 0) == 0) what = what.substr(9);
  std::vector<std::string> items = {what};
  items.insert(items.end(), words.begin(), words.end());
  return ExpectedOneOf(items);
}

std::vector<double> Numbers(double value) { return {value}; }
std::vector<double> Numbers(int value) { return {static_cast<double>(value)}; }
std::vector<double> Numbers(const std::optional<double>& value) {
  return value ? std::vector<double>{*value} : std::vector<double>{};
}
std::vector<double> Numbers(const std::vector<double>& value) { return value; }
std::vector<double> Numbers(const std::vector<int>& value) {
  return std::vector<double>(value.begin(), value.end());
}

bool Range::Contains(double x) const {
  if (!std::isfinite(x)) return false;
  if (lower && (lower->inclusive ? x < lower->value : x <= lower->value)) return false;
  if (upper && (upper->inclusive ? x > upper->value : x >= upper->value)) return false;
  return true;
}

std::string Range::Text() const {
  if (lower && upper) {
    if (integer && lower->inclusive && upper->inclusive) {
      return Number(lower->value) + ".." + Number(upper->value);
    }
    return std::string("in ") + (lower->inclusive ? "[" : "(") + Number(lower->value) + ", " +
           Number(upper->value) + (upper->inclusive ? "]" : ")");
  }
  if (lower) return (lower->inclusive ? ">= " : "> ") + Number(lower->value);
  if (upper) return (upper->inclusive ? "<= " : "< ") + Number(upper->value);
  return "finite";
}

}  // namespace option_internal

BoundOption<std::string>& OptionBinder::AddChoice(std::string name, std::string* field,
                                                  const std::vector<std::string>& choices,
                                                  std::string help) {
  std::vector<std::pair<std::string, std::string>> pairs;
  for (const auto& c : choices) pairs.emplace_back(c, c);
  return AddChoice<std::string>(std::move(name), field, std::move(pairs), std::move(help));
}

std::vector<std::string> OptionBinder::Names() const {
  std::vector<std::string> names;
  for (const auto& e : entries_) names.push_back(e->name());
  return names;
}

std::vector<OptionInfo> OptionBinder::List() const {
  std::vector<OptionInfo> list;
  for (const auto& e : entries_) list.push_back({e->name(), e->Text(), e->help()});
  return list;
}

OptionEntry* OptionBinder::Find(const std::string& name) const {
  for (const auto& e : entries_) {
    if (e->name() == name) return e.get();
  }
  return nullptr;
}

std::string OptionBinder::Prefix() const { return owner_.empty() ? "" : owner_ + " option "; }

void OptionBinder::Set(const std::map<std::string, std::string>& values) {
  for (const auto& [key, value] : values) {
    if (Find(key) != nullptr) continue;
    std::string known;
    for (const auto& e : entries_) known += (known.empty() ? "" : ", ") + e->name();
    throw InvalidArgument("unknown option '" + key + "'" + (owner_.empty() ? "" : " of " + owner_) +
                          " (known: " + (known.empty() ? "none" : known) + ")");
  }
  for (const bool first : {true, false}) {
    for (const auto& [key, value] : values) {
      OptionEntry* entry = Find(key);
      if (entry->AssignedFirst() != first) continue;
      if (std::string why = entry->Assign(value); !why.empty()) {
        throw InvalidArgument(Prefix() + why);
      }
    }
  }
}

bool OptionBinder::Validate(std::string* error) const {
  for (const auto& e : entries_) {
    if (std::string why = e->Violation(); !why.empty()) {
      if (error) *error = Prefix() + why;
      return false;
    }
  }
  return true;
}

}  // namespace stereoloop
