// lib/ppd/sim/scenario.cpp: a scenario file's text through what Scenario::load
// does with it (Json::parse, then Scenario::fromJson). Bad input must be
// refused with JsonError or ScenarioError; a scenario that is accepted must
// read the same with the same seed (sampling is a function of the seed).
#include "fuzz_common.hpp"
#include "fuzz_json_input.hpp"

#include "ppd/json.hpp"
#include "ppd/sim/scenario.hpp"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::optional<ppd::Json> input = ppd::fuzz::jsonInput(data, size);
  if (!input) return 0;
  const ppd::Json& json = *input;
  // The seed from the input's length: different inputs sample differently.
  const uint64_t seed = size * 2654435761u;
  try {
    const ppd::sim::Scenario s = ppd::sim::Scenario::fromJson(json, seed);
    const ppd::sim::Scenario t = ppd::sim::Scenario::fromJson(json, seed);
    FUZZ_CHECK(std::isfinite(s.duration) && s.duration > 0, "accepted a duration of %g s", s.duration);
    FUZZ_CHECK(s.name == t.name && s.duration == t.duration && s.actors.size() == t.actors.size() &&
                   s.intended_events == t.intended_events,
               "the same seed read two different scenarios");
  } catch (const ppd::sim::ScenarioError&) {
  }
  return 0;
}
