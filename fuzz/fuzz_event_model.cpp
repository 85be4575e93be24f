// lib/ppd/events/recogniser.cpp: an event model file's text through what
// Model::load does with it (Json::parse, then Model::fromJson). Bad input
// must be refused with JsonError or ModelError; a model that is accepted
// must round-trip: what Model::save writes (toJson) reads back (fromJson)
// to a model that writes the same JSON again.
#include "fuzz_common.hpp"
#include "fuzz_json_input.hpp"

#include "ppd/events/recogniser.hpp"
#include "ppd/json.hpp"


extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::optional<ppd::Json> input = ppd::fuzz::jsonInput(data, size);
  if (!input) return 0;
  const ppd::Json& json = *input;
  ppd::ev::Model model;
  try {
    model = ppd::ev::Model::fromJson(json);
  } catch (const ppd::ev::ModelError&) {
    return 0;
  }
  const std::string saved = model.toJson().dump();
  ppd::ev::Model reread;
  try {
    reread = ppd::ev::Model::fromJson(ppd::Json::parse(saved));
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, "a saved model does not load: %s\n%.2000s", e.what(), saved.c_str());
  }
  const std::string resaved = reread.toJson().dump();
  FUZZ_CHECK(resaved == saved, "the model changed through save and load:\n%.2000s\n%.2000s", saved.c_str(),
             resaved.c_str());
  return 0;
}
