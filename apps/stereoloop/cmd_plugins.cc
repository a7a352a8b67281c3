// stereoloop plugins [--json]: what is registered, with parameters, options, units and origins.
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_common.h"
#include "commands.h"
#include "stereoloop/controller.h"
#include "stereoloop/experiments/json_output.h"
#include "stereoloop/matcher.h"
#include "stereoloop/metric.h"
#include "stereoloop/metric_selection.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"

namespace stereoloop::cli {

namespace {

struct PluginsOptions {
  bool json = false;  // --json: one JSON object on stdout instead of text.

  bool IsValid(std::string*) const { return true; }
};

const char* KindName(ParameterKind kind) {
  switch (kind) {
    case ParameterKind::kReal:
      return "real";
    case ParameterKind::kInteger:
      return "integer";
    case ParameterKind::kOdd:
      return "odd";
    case ParameterKind::kMultipleOf:
      return "multiple_of";
    case ParameterKind::kChoice:
      return "choice";
  }
  return "?";
}

Json ParameterJson(const Parameter& p) {
  Json choices = Json::array();
  for (const auto& [code, label] : p.choices) choices.push_back({{"code", code}, {"label", label}});
  return {{"name", p.name},
          {"kind", KindName(p.kind)},
          {"lo", ParameterValueJson(p, p.lo)},
          {"hi", ParameterValueJson(p, p.hi)},
          {"step", ParameterValueJson(p, p.step)},
          {"default", ParameterValueJson(p, p.default_value)},
          {"choices", choices},
          {"help", p.help},
          {"domain", p.DescribeDomain()}};
}

Json PluginsJson() {
  Json out;
  out["matchers"] = Json::array();
  for (const auto& e : MatcherRegistry::Instance().Entries()) {
    const auto matcher = e.factory();
    Json params = Json::array();
    for (const auto& p : matcher->Spec().parameters()) params.push_back(ParameterJson(p));
    Json rules = Json::array();
    for (const auto& r : matcher->Spec().rules()) rules.push_back(r.description);
    out["matchers"].push_back({{"name", e.name},
                               {"help", e.help},
                               {"origin", e.origin},
                               {"parameters", params},
                               {"rules", rules}});
  }
  out["metrics"] = Json::array();
  for (const auto& e : MetricRegistry::Instance().Entries()) {
    const MetricInfo info = e.factory()->Info();
    out["metrics"].push_back({{"name", e.name},
                              {"help", e.help},
                              {"unit", info.unit},
                              {"direction", DirectionName(info.direction)},
                              {"needs_ground_truth", info.needs_ground_truth},
                              {"origin", e.origin}});
  }
  out["scenes"] = Json::array();
  for (const auto& e : SceneRegistry::Instance().Entries()) {
    out["scenes"].push_back({{"name", e.name}, {"help", e.help}, {"origin", e.origin}});
  }
  out["controllers"] = Json::array();
  for (const auto& e : ControllerRegistry::Instance().Entries()) {
    const auto controller = e.factory();
    Json options = Json::array();
    for (const auto& o : controller->OptionList()) {
      options.push_back({{"name", o.name}, {"default", o.default_value}, {"help", o.help}});
    }
    out["controllers"].push_back({{"name", e.name},
                                  {"help", e.help},
                                  {"origin", e.origin},
                                  {"online", controller->SupportsOnline() || controller->SearchesEachFrame()},
                                  {"options", options}});
  }
  return out;
}

std::string Pad(const std::string& s, std::size_t width) {
  return s.size() >= width ? s + " " : s + std::string(width - s.size(), ' ');
}

std::string OriginSuffix(const std::string& origin) {
  return origin == "built-in" ? "" : "  [module " + origin + "]";
}

void PrintText(std::ostream& out) {
  out << "matchers:\n";
  for (const auto& e : MatcherRegistry::Instance().Entries()) {
    out << "  " << Pad(e.name, 16) << e.help << OriginSuffix(e.origin) << "\n";
    const auto matcher = e.factory();
    for (const auto& p : matcher->Spec().parameters()) {
      out << "      " << Pad(p.name, 20) << Pad(KindName(p.kind), 12) << Pad(p.DescribeDomain(), 34)
          << Pad("default " + p.Format(p.default_value), 16) << p.help << "\n";
    }
    for (const auto& r : matcher->Spec().rules()) out << "      rule: " << r.description << "\n";
  }
  out << "metrics:\n";
  for (const auto& e : MetricRegistry::Instance().Entries()) {
    const MetricInfo info = e.factory()->Info();
    std::ostringstream tags;
    tags << "[" << info.unit << ", " << DirectionName(info.direction)
         << (info.needs_ground_truth ? ", needs GT" : ", GT-free") << "]";
    out << "  " << Pad(e.name, 16) << Pad(tags.str(), 30) << e.help << OriginSuffix(e.origin)
        << "\n";
  }
  out << "scenes:\n";
  for (const auto& e : SceneRegistry::Instance().Entries()) {
    out << "  " << Pad(e.name, 16) << e.help << OriginSuffix(e.origin) << "\n";
  }
  out << "controllers:\n";
  for (const auto& e : ControllerRegistry::Instance().Entries()) {
    const auto controller = e.factory();
    out << "  " << Pad(e.name, 16)
        << Pad(controller->SupportsOnline() || controller->SearchesEachFrame() ? "[offline, online]"
                                                                              : "[offline]",
               20)
        << e.help
        << OriginSuffix(e.origin) << "\n";
    for (const auto& o : controller->OptionList()) {
      out << "      " << Pad(o.name, 20) << Pad("default " + o.default_value, 20) << o.help << "\n";
    }
  }
}

}  // namespace

int RunPlugins(int argc, char** argv) {
  PluginsOptions options;
  CLI::App app{
      "List every registered plugin: matchers with their parameters, metrics with unit "
      "and direction, scene sources, controllers with their options; each with its "
      "origin (built-in or module path).",
      "stereoloop plugins"};
  app.add_flag("--json", options.json, "Print one JSON object instead of text");
  ParseArguments(app, argc, argv);
  std::string error;
  RequireValid(options.IsValid(&error), error);

  if (options.json) {
    std::cout << DumpJson(PluginsJson());
  } else {
    PrintText(std::cout);
  }
  return kExitOk;
}

}  // namespace stereoloop::cli
