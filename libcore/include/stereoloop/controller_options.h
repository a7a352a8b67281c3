// Controller options declared once, as COLMAP's OptionManager binds flags to fields: each option
// is a name bound to a field of the controller's Options struct, with its help and its valid
// range. From that one declaration come
//  - the option list `stereoloop plugins` prints, defaults rendered from the fields' in-class
//    defaults (OptionBinder::List on a default-constructed Options);
//  - the parsing of `--option KEY=VALUE`: parse, range-check, assign (OptionBinder::Set);
//  - the range check of an Options struct filled in code (OptionBinder::Validate).
//
// A controller writes one function that declares its options on a given Options object
//
//   void Declare(OptionBinder& b, Options& o) {
//     b.Add("gain", &o.gain, "integrator gain, > 0").GreaterThan(0);
//     b.Add("dither", &o.dither, "amplitude [box], (0, 0.5]; auto = per actuator")
//         .GreaterThan(0).AtMost(0.5).Note("of the box, or auto").Word("auto", 0.0);
//     b.AddChoice("loss", &o.loss, {{"none", Loss::kNone}, {"cauchy", Loss::kCauchy}}, "...");
//   }
//
// and binds it three times: to `Options()` in OptionList, to a copy of the current options in
// SetOptions (the copy is assigned back only when everything passed), and to a copy of itself in
// Options::IsValid. Checks that involve several fields or the plant stay in IsValid.
//
// Messages name the owner (the controller's registered name) and the option:
//   es option gain = 'fast': not a number
//   es option gain = -1; must be > 0
//   unknown option 'gian' of es (known: preset, dither, ..., max_iterations)
#pragma once

#include <cassert>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "stereoloop/controller.h"
#include "stereoloop/error.h"

namespace stereoloop {

// Text and values of the field types an option can bind; used by BoundOption.
namespace option_internal {

// Numeric fields take a range; lists are checked value by value.
template <typename T>
concept Numeric = std::is_same_v<T, double> || std::is_same_v<T, int> ||
    std::is_same_v<T, std::optional<double>> || std::is_same_v<T, std::vector<double>> ||
    std::is_same_v<T, std::vector<int>>;
// Types OptionBinder::Add binds (enums and other closed sets go through AddChoice).
template <typename T>
concept Parsable = Numeric<T> || std::is_same_v<T, bool> || std::is_same_v<T, std::string>;

// Parses option text into a value; false for malformed text. Numbers must use the whole text and
// be finite; integers must fit an int; bools are true/1/yes/on or false/0/no/off; lists are
// comma-separated, without empty items. An optional is set by any number.
bool Parse(const std::string& text, double* value);
bool Parse(const std::string& text, int* value);
bool Parse(const std::string& text, bool* value);
bool Parse(const std::string& text, std::string* value);
bool Parse(const std::string& text, std::optional<double>* value);
bool Parse(const std::string& text, std::vector<double>* value);
bool Parse(const std::string& text, std::vector<int>* value);

// A value as option text: numbers as printf's %g, bools as true/false, lists comma-separated
// ("(empty)" for none), an unset optional as "(unset)".
std::string Render(double value);
std::string Render(int value);
std::string Render(bool value);
std::string Render(const std::string& value);
std::string Render(const std::optional<double>& value);
std::string Render(const std::vector<double>& value);
std::string Render(const std::vector<int>& value);

// What a malformed text should have been: "not a number", "not an integer", "expected true or
// false", "expected a comma-separated list of numbers" (the first three as ParseOptionDouble,
// ParseOptionInt and ParseOptionBool say it).
std::string Malformed(const double*);
std::string Malformed(const int*);
std::string Malformed(const bool*);
std::string Malformed(const std::string*);
std::string Malformed(const std::optional<double>*);
std::string Malformed(const std::vector<double>*);
std::string Malformed(const std::vector<int>*);
// The same, when named words are accepted too: "expected a number or auto".
std::string MalformedOr(const std::string& malformed, const std::vector<std::string>& words);
// "expected a, b or c".
std::string ExpectedOneOf(const std::vector<std::string>& words);

// The numbers of a value a range applies to (none for an unset optional).
std::vector<double> Numbers(double value);
std::vector<double> Numbers(int value);
std::vector<double> Numbers(const std::optional<double>& value);
std::vector<double> Numbers(const std::vector<double>& value);
std::vector<double> Numbers(const std::vector<int>& value);

struct Bound {
  double value = 0.0;
  bool inclusive = true;
};
// A valid range; both ends optional. Non-finite numbers are never in range.
struct Range {
  std::optional<Bound> lower, upper;
  bool integer = false;  // Renders [lo, hi] as "lo..hi".

  bool Contains(double x) const;
  // "> 0", ">= 1", "in (0, 0.5]", "1..30" (integers, both ends inclusive); "" without bounds.
  std::string Text() const;
};

}  // namespace option_internal

// One declared option of any type: what OptionBinder needs to list, set and check it.
class OptionEntry {
 public:
  virtual ~OptionEntry() = default;
  const std::string& name() const { return name_; }
  const std::string& help() const { return help_; }

  // The field's value as option text (its default when bound to a default Options).
  virtual std::string Text() const = 0;
  // Parses and checks `text`, then assigns the field; on failure leaves it alone and returns why
  // ("gain = 'fast': not a number", "gain = -1; must be > 0"), else "".
  virtual std::string Assign(const std::string& text) = 0;
  // Why the field's current value is not valid, or "".
  virtual std::string Violation() const = 0;
  // Presets are assigned before the other options so that those override them.
  virtual bool AssignedFirst() const { return false; }

 protected:
  OptionEntry(std::string name, std::string help)
      : name_(std::move(name)), help_(std::move(help)) {}

 private:
  std::string name_;
  std::string help_;
};

// An option bound to a field of type T. The range methods exist for numeric fields only; they and
// Note / Word / Require return the option, so a declaration reads as one chain.
template <typename T>
class BoundOption final : public OptionEntry {
 public:
  BoundOption(std::string name, T* field, std::string help)
      : OptionEntry(std::move(name), std::move(help)), field_(field) {
    assert(field != nullptr);
    if constexpr (std::is_same_v<T, int> || std::is_same_v<T, std::vector<int>>) {
      range_.integer = true;
    }
  }

  // Valid range: value > v, >= v, < v, <= v. A list's every value must be in range.
  BoundOption& GreaterThan(double v) requires option_internal::Numeric<T> {
    range_.lower = option_internal::Bound{v, false};
    return *this;
  }
  BoundOption& AtLeast(double v) requires option_internal::Numeric<T> {
    range_.lower = option_internal::Bound{v, true};
    return *this;
  }
  BoundOption& LessThan(double v) requires option_internal::Numeric<T> {
    range_.upper = option_internal::Bound{v, false};
    return *this;
  }
  BoundOption& AtMost(double v) requires option_internal::Numeric<T> {
    range_.upper = option_internal::Bound{v, true};
    return *this;
  }
  // Words after the range in a message, e.g. the unit: "must be in (0, 1] (normalised units)".
  BoundOption& Note(std::string note) {
    note_ = std::move(note);
    return *this;
  }
  // A named value, e.g. Word("auto", 0.0) or Word("none", std::nullopt). Given as text it is
  // exempt from the range and the requirements (a number equal to it is not); the field holding
  // it renders as the first word of that value, and passes Validate.
  BoundOption& Word(std::string word, T value) {
    words_.emplace_back(std::move(word), std::move(value));
    return *this;
  }
  // A check beyond the range; `must` completes "NAME = VALUE; ...", e.g. "must not be empty".
  BoundOption& Require(std::function<bool(const T&)> ok, std::string must) {
    requirements_.emplace_back(std::move(ok), std::move(must));
    return *this;
  }
  // Only the words are valid values (AddChoice).
  BoundOption& WordsOnly() {
    words_only_ = true;
    return *this;
  }

  std::string Text() const override {
    if (const std::string* word = WordOf(*field_)) return *word;
    return Raw(*field_);
  }

  std::string Assign(const std::string& text) override {
    for (const auto& [word, value] : words_) {
      if (text == word) {
        *field_ = value;
        return {};
      }
    }
    T value{};
    if (!ParseValue(text, &value)) return name() + " = '" + text + "': " + Malformed();
    if (std::string why = Check(value); !why.empty()) return why;
    *field_ = std::move(value);
    return {};
  }

  std::string Violation() const override {
    if (WordOf(*field_) != nullptr) return {};
    if (words_only_) return name() + " = '" + Raw(*field_) + "': " + Malformed();
    return Check(*field_);
  }

 private:
  const std::string* WordOf(const T& value) const {
    for (const auto& [word, v] : words_) {
      if (v == value) return &word;
    }
    return nullptr;
  }

  bool ParseValue(const std::string& text, T* value) const {
    if constexpr (option_internal::Parsable<T>) {
      return !words_only_ && option_internal::Parse(text, value);
    } else {
      return false;  // Choices: only the words.
    }
  }

  static std::string Raw(const T& value) {
    if constexpr (option_internal::Parsable<T>) {
      return option_internal::Render(value);
    } else if constexpr (std::is_enum_v<T>) {
      return std::to_string(static_cast<long long>(value));
    } else {
      return "?";
    }
  }

  std::string Malformed() const {
    std::vector<std::string> words;
    for (const auto& [word, v] : words_) words.push_back(word);
    if constexpr (option_internal::Parsable<T>) {
      if (!words_only_) {
        const T* tag = nullptr;
        const std::string malformed = option_internal::Malformed(tag);
        return words.empty() ? malformed : option_internal::MalformedOr(malformed, words);
      }
    }
    return option_internal::ExpectedOneOf(words);
  }

  // The range and the requirements; "" when the value passes.
  std::string Check(const T& value) const {
    if constexpr (option_internal::Numeric<T>) {
      const std::vector<double> numbers = option_internal::Numbers(value);
      for (double x : numbers) {
        if (!range_.Contains(x)) {
          return name() + " = " + Raw(value) + "; " + (numbers.size() > 1 ? "each value " : "") +
                 "must be " + range_.Text() + (note_.empty() ? "" : " " + note_);
        }
      }
    }
    for (const auto& [ok, must] : requirements_) {
      if (!ok(value)) return name() + " = " + Raw(value) + "; " + must;
    }
    return {};
  }

  T* field_;
  option_internal::Range range_;
  std::string note_;
  std::vector<std::pair<std::string, T>> words_;
  bool words_only_ = false;
  std::vector<std::pair<std::function<bool(const T&)>, std::string>> requirements_;
};

// A preset: a name that replaces the whole Options object (e.g. es's preset=paper), assigned
// before the other options. The first preset is the one the defaults equal.
template <typename T>
class PresetOption final : public OptionEntry {
 public:
  PresetOption(std::string name, T* target, std::vector<std::pair<std::string, T>> presets,
               std::string help)
      : OptionEntry(std::move(name), std::move(help)),
        target_(target),
        presets_(std::move(presets)) {
    assert(target != nullptr && !presets_.empty());
  }

  std::string Text() const override { return presets_.front().first; }
  std::string Assign(const std::string& text) override {
    for (const auto& [word, value] : presets_) {
      if (text == word) {
        *target_ = value;
        return {};
      }
    }
    std::vector<std::string> words;
    for (const auto& [word, value] : presets_) words.push_back(word);
    return name() + " = '" + text + "': " + option_internal::ExpectedOneOf(words);
  }
  std::string Violation() const override { return {}; }
  bool AssignedFirst() const override { return true; }

 private:
  T* target_;
  std::vector<std::pair<std::string, T>> presets_;
};

// The options of one controller, each bound to a field. Holds pointers to the fields: it must
// not outlive the Options object it was declared on. Option names are unique (asserted).
class OptionBinder {
 public:
  // `owner` names the controller in messages ("es option gain = ..."); empty = no owner.
  explicit OptionBinder(std::string owner = {}) : owner_(std::move(owner)) {}
  OptionBinder(OptionBinder&&) = default;
  OptionBinder& operator=(OptionBinder&&) = default;

  // An option bound to a double, int, bool, std::string, std::optional<double> (set by a number,
  // unset by a Word) or a list of doubles or ints ("1" or "1,20").
  template <typename T>
  requires option_internal::Parsable<T> BoundOption<T>
  &Add(std::string name, T* field, std::string help) {
    return Emplace(std::make_unique<BoundOption<T>>(std::move(name), field, std::move(help)));
  }

  // An option whose valid values are named (an enum, a closed set of strings); the field renders
  // as its name.
  template <typename T>
  BoundOption<T>& AddChoice(std::string name, T* field,
                            std::vector<std::pair<std::string, T>> choices, std::string help) {
    auto& option =
        Emplace(std::make_unique<BoundOption<T>>(std::move(name), field, std::move(help)));
    for (auto& [word, value] : choices) option.Word(std::move(word), std::move(value));
    return option.WordsOnly();
  }
  BoundOption<std::string>& AddChoice(std::string name, std::string* field,
                                      const std::vector<std::string>& choices, std::string help);

  // A preset option (see PresetOption); `target` is the whole Options object.
  template <typename T>
  void AddPreset(std::string name, T* target, std::vector<std::pair<std::string, T>> presets,
                 std::string help) {
    Emplace(std::make_unique<PresetOption<T>>(std::move(name), target, std::move(presets),
                                              std::move(help)));
  }

  const std::string& owner() const { return owner_; }
  // Option names in declaration order.
  std::vector<std::string> Names() const;
  // Name, current value as text and help of every option, in declaration order.
  std::vector<OptionInfo> List() const;
  // Assigns KEY=VALUE text: presets first, then the other keys. Throws InvalidArgument for an
  // unknown key (listing the known ones; checked before anything is assigned), malformed text or
  // a value out of range. A throw may leave earlier keys assigned: bind a copy of the options.
  void Set(const std::map<std::string, std::string>& values);
  // Whether every field's current value is valid (range, requirements, choices), checked in
  // declaration order; the first violation goes to `error` with the owner's prefix.
  bool Validate(std::string* error) const;

 private:
  template <typename E>
  E& Emplace(std::unique_ptr<E> entry) {
    assert(Find(entry->name()) == nullptr && "an option is declared twice");
    E& ref = *entry;
    entries_.push_back(std::move(entry));
    return ref;
  }
  OptionEntry* Find(const std::string& name) const;
  std::string Prefix() const;  // "es option " or "".

  std::string owner_;
  std::vector<std::unique_ptr<OptionEntry>> entries_;
};

// The two Controller members that follow from one declaration: `declare(binder, options)` binds
// every option of an Options struct (with IsValid(std::string*)) to its fields.
//
//   std::vector<OptionInfo> Mine::OptionList() const {
//     return DeclaredOptionList<Options>(kName, Declare);
//   }
//   void Mine::SetOptions(const std::map<std::string, std::string>& values) {
//     options_ = DeclaredOptionsSet(kName, Declare, options_, values);
//   }

// The option list, with the defaults of a default-constructed Options.
template <typename Options, typename Declare>
std::vector<OptionInfo> DeclaredOptionList(const std::string& owner, Declare&& declare) {
  Options defaults;
  OptionBinder binder(owner);
  declare(binder, defaults);
  return binder.List();
}

// `current` with `values` parsed, range-checked and assigned, then Options::IsValid; throws
// InvalidArgument (an unknown key, a bad value, or "<message_prefix><why>" for a broken
// combination) and leaves the caller's options untouched, since it returns a copy.
template <typename Options, typename Declare>
Options DeclaredOptionsSet(const std::string& owner, Declare&& declare, const Options& current,
                           const std::map<std::string, std::string>& values,
                           const std::string& message_prefix = "") {
  Options o = current;
  OptionBinder binder(owner);
  declare(binder, o);
  binder.Set(values);
  std::string why;
  if (!o.IsValid(&why)) throw InvalidArgument(message_prefix + why);
  return o;
}

}  // namespace stereoloop
