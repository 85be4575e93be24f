#include "ppd/json.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using ppd::Json;
using ppd::JsonError;

TEST(Json, RoundTripsEveryType) {
  const std::string text =
      R"({"n":null,"b":true,"f":false,"x":-1.5e-7,"i":42,"s":"a\"b\\c\n\u00e9\ud83d\ude97","a":[1,[2,{}],[]],"o":{"k":"v"}})";
  const Json j = Json::parse(text);
  EXPECT_TRUE(j.find("n")->isNull());
  EXPECT_TRUE(j.find("b")->asBool());
  EXPECT_DOUBLE_EQ(j.find("x")->asNumber(), -1.5e-7);
  EXPECT_EQ(j.find("s")->asString(), "a\"b\\c\n\xc3\xa9\xf0\x9f\x9a\x97");
  EXPECT_EQ(j.find("a")->size(), 3u);
  EXPECT_EQ(Json::parse(j.dump()), j);
}

TEST(Json, NumbersKeepTheirBits) {
  for (double d : {0.1, 1.0 / 3.0, 1e308, 5e-324, -0.0, 123456789.0}) {
    Json j(d);
    EXPECT_EQ(Json::parse(j.dump()).asNumber(), d) << j.dump();
  }
  EXPECT_EQ(Json(NAN).dump(), "null");
}

TEST(Json, BadTextSaysWhereAndWhy) {
  const char* bad[] = {"", "{", "[1,]", "{\"a\" 1}", "{\"a\":1,\"a\":2}", "tru", "01", "1.", "-",
                       "\"\\x\"", "\"\\ud800\"", "\"a\nb\"", "[1] 2", "1e999", "{\"a\":}"};
  for (const char* t : bad) {
    try {
      Json::parse(t);
      ADD_FAILURE() << "accepted: " << t;
    } catch (const JsonError& e) {
      EXPECT_GE(e.line(), 1);
      EXPECT_NE(std::string(e.what()).find("line"), std::string::npos);
    }
  }
  try {
    Json::parse("{\n  \"a\": [1, 2,\n   x]}");
    ADD_FAILURE() << "accepted a bare x in an array";
  } catch (const JsonError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.column(), 4);
  }
}

TEST(Json, DeepNestingIsRefusedNotACrash) {
  std::string deep(100000, '[');
  EXPECT_THROW(Json::parse(deep), JsonError);
  std::string ok(200, '[');
  ok += std::string(200, ']');
  EXPECT_NO_THROW(Json::parse(ok));
}

TEST(Json, WrongTypeAccessThrows) {
  const Json j = Json::parse("[1]");
  EXPECT_THROW(j.asString(), std::logic_error);
  EXPECT_EQ(j.find("x"), nullptr);
}
