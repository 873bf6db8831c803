// What a glTF input passes to chibi's glTF output (issue 13): the JSON writer (compact, escapes,
// numbers as read).
#include <chibi/io/detail/json.hpp>
#include <chibi/io/gltf.hpp>
#include <chibi/samples/samples.hpp>

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace json = chibi::detail::io::json;

namespace {

/// Two JSON values are the same (type, value, members in order), offsets and literals aside.
bool same(const json::Value& a, const json::Value& b) {
  if (a.type != b.type) return false;
  switch (a.type) {
    case json::Value::Type::null:
      return true;
    case json::Value::Type::boolean:
      return a.boolean == b.boolean;
    case json::Value::Type::number:
      return a.number == b.number && std::signbit(a.number) == std::signbit(b.number);
    case json::Value::Type::string:
      return a.string == b.string;
    case json::Value::Type::array:
      if (a.items.size() != b.items.size()) return false;
      for (std::size_t k = 0; k < a.items.size(); ++k)
        if (!same(a.items[k], b.items[k])) return false;
      return true;
    case json::Value::Type::object:
      if (a.members.size() != b.members.size()) return false;
      for (std::size_t k = 0; k < a.members.size(); ++k)
        if (a.members[k].first != b.members[k].first || !same(a.members[k].second, b.members[k].second)) return false;
      return true;
  }
  return false;
}

json::Value parse(const std::string& s) { return json::parse(s, "test", "test.json"); }

json::Value number(double x) {
  json::Value v;
  v.type = json::Value::Type::number;
  v.number = x;
  return v;
}

}  // namespace

TEST_CASE("glTF pass-through: the JSON writer is compact, escapes strings and writes numbers as read") {
  // nested objects, escapes (a 2-byte and a 4-byte character, a control character, \/), large
  // integers, -0, 1.0 and 1E5 kept as written, a number too small for a double (0)
  const std::string text =
      " { \"a\" : [ 1 , 2.5 , \"\\u00e9\\ud83d\\ude00\\u0001\\n\\t\\\"\\\\\\/\" ] , \"b\" : { \"c\" : null , "
      "\"d\" : true , \"e\" : false , \"f\" : { } , \"g\" : [ ] } , \"big\" : 12345678901234567890 , "
      "\"neg\" : -0 , \"one\" : 1.0 , \"e5\" : 1E5 , \"tiny\" : 1e-400 } ";
  const json::Value v = parse(text);
  const std::string out = json::to_text(v);
  CHECK(out ==
        "{\"a\":[1,2.5,\"\xC3\xA9\xF0\x9F\x98\x80\\u0001\\n\\t\\\"\\\\/\"],\"b\":{\"c\":null,\"d\":true,\"e\":false,"
        "\"f\":{},\"g\":[]},\"big\":12345678901234567890,\"neg\":-0,\"one\":1.0,\"e5\":1E5,\"tiny\":0}");
  CHECK(same(parse(out), v));
  CHECK(json::to_text(parse(out)) == out);  // a fixed point
  // numbers made in code: integers below 2^53 as integers, others the shortest text that reads back
  CHECK(json::to_text(number(3)) == "3");
  CHECK(json::to_text(number(-42)) == "-42");
  CHECK(json::to_text(number(-0.0)) == "-0");
  CHECK(json::to_text(number(9007199254740991.0)) == "9007199254740991");
  CHECK(json::to_text(number(0.1)) == "0.1");
  CHECK(json::to_text(number(1e300)) == "1e+300");
  for (const double x : {0.1, 1.0 / 3, 2.0 / 3 * 1e-300, 123456.789e10, std::numeric_limits<double>::denorm_min(),
                         std::numeric_limits<double>::max(), 9007199254740993.0 * 4})
    CHECK(parse(json::to_text(number(x))).number == x);
  json::Value changed = v;  // a number changed after reading is written from its value
  changed.members[0].second.items[0].number = 7;
  CHECK(json::to_text(changed).rfind("{\"a\":[7,", 0) == 0);
  // NaN and infinities have no JSON text
  for (const double x : {std::nan(""), std::numeric_limits<double>::infinity()}) {
    try {
      (void)json::to_text(number(x));
      FAIL("no exception");
    } catch (const chibi::Error& e) {
      CHECK(e.code() == chibi::ErrorCode::invalid_argument);
      CHECK(std::string(e.what()).find("not finite") != std::string::npos);
    }
  }
  // a string that is not UTF-8 (made in code) is written with '_' for its non-ASCII bytes
  json::Value bad;
  bad.type = json::Value::Type::string;
  bad.string = "a\xff\xc3";
  CHECK(json::to_text(bad) == "\"a__\"");
}
