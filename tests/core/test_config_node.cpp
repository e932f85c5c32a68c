#include <gtest/gtest.h>

#include "core/config_node.hpp"

using rmgs::core::ConfigError;
using rmgs::core::ConfigNode;

namespace {

// The message of the ConfigError thrown by f, or "" if none.
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ConfigNode, ReadsTypedValuesAndDefaults) {
  const auto root = ConfigNode::from_string(
      "a: 3\nb: 2.5\nname: x\nflag: true\nlist: [1, 2, 3]\nsec:\n  k: 7\n", "t.yaml");
  EXPECT_EQ(root.get<int>("a"), 3);
  EXPECT_DOUBLE_EQ(root.get<double>("b"), 2.5);
  EXPECT_EQ(root.get<std::string>("name"), "x");
  EXPECT_TRUE(root.get<bool>("flag"));
  EXPECT_EQ(root.get<std::vector<double>>("list").size(), 3u);
  EXPECT_EQ(root.get_or<int>("missing", 42), 42);
  EXPECT_EQ(root.child("sec").get<std::uint32_t>("k"), 7u);
  EXPECT_NO_THROW(root.check_no_unknown_keys());
}

TEST(ConfigNode, UnknownKeyIsNamedWithFileAndLine) {
  const auto root = ConfigNode::from_string("a: 1\nsec:\n  k: 2\n  typo: 3\n", "server.yaml");
  root.get<int>("a");
  root.child("sec").get<int>("k");
  const std::string msg = error_of([&] { root.check_no_unknown_keys(); });
  EXPECT_NE(msg.find("server.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'sec.typo'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 4"), std::string::npos) << msg;
}

TEST(ConfigNode, UnreadSectionIsUnknown) {
  const auto root = ConfigNode::from_string("a: 1\nextra:\n  b: 2\n", "f.yaml");
  root.get<int>("a");
  EXPECT_NE(error_of([&] { root.check_no_unknown_keys(); }).find("'extra'"), std::string::npos);
}

TEST(ConfigNode, OutOfRangeNamesKeyAndBounds) {
  const auto root = ConfigNode::from_string("rate: 5000\nsec:\n  alpha: -1\n", "c.yaml");
  const std::string msg = error_of([&] { root.get_in_range<double>("rate", 1.0, 0.0, 1000.0); });
  EXPECT_NE(msg.find("'rate'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("c.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[0, 1000]"), std::string::npos) << msg;
  const std::string nested =
      error_of([&] { root.child("sec").get_in_range<int>("alpha", 0, 0, 5); });
  EXPECT_NE(nested.find("'sec.alpha'"), std::string::npos) << nested;
}

TEST(ConfigNode, WrongTypesAreErrors) {
  const auto root = ConfigNode::from_string("n: abc\nu: -3\nf: .nan\nl: [1, x]\n", "w.yaml");
  EXPECT_NE(error_of([&] { root.get<double>("n"); }).find("expected a number, got 'abc'"),
            std::string::npos);
  EXPECT_FALSE(error_of([&] { root.get<std::uint32_t>("u"); }).empty());
  EXPECT_FALSE(error_of([&] { root.get<double>("f"); }).empty()) << "NaN must be refused";
  EXPECT_NE(error_of([&] { root.get<std::vector<double>>("l"); }).find("element 1"),
            std::string::npos);
}

TEST(ConfigNode, MissingRequiredAndChoices) {
  const auto root = ConfigNode::from_string("backend: gpu\n", "r.yaml");
  EXPECT_NE(error_of([&] { root.get<int>("port"); }).find("required but missing"),
            std::string::npos);
  const std::string msg = error_of([&] {
    root.get_choice("backend", "auto", {"auto", "cpu", "cuda"});
  });
  EXPECT_NE(msg.find("'gpu' is not one of: auto, cpu, cuda"), std::string::npos) << msg;
  EXPECT_NE(error_of([&] { root.get_fixed_list("backend", 3); }), "");
}

TEST(ConfigNode, BadFileAndBadYaml) {
  EXPECT_NE(error_of([] { ConfigNode::load_file("/nonexistent/x.yaml"); }).find("cannot be opened"),
            std::string::npos);
  EXPECT_NE(
      error_of([] { ConfigNode::from_string("a: [1, 2", "bad.yaml"); }).find("not valid YAML"),
      std::string::npos);
  EXPECT_NE(error_of([] { ConfigNode::from_string("- 1\n- 2\n", "seq.yaml"); }).find("mapping"),
            std::string::npos);
}

TEST(FormatNumber, ShortestTextThatReadsBackExactly) {
  EXPECT_EQ(rmgs::core::format_number(0.02326), "0.02326");
  EXPECT_EQ(rmgs::core::format_number(200.0), "200");
  EXPECT_EQ(rmgs::core::format_number(-1e-5), "-1e-05");
  for (double v : {0.1 + 0.2, 646.78472, 1.0 / 3.0, -0.4930665907800898}) {
    const auto root =
        rmgs::core::ConfigNode::from_string("v: " + rmgs::core::format_number(v), "n");
    EXPECT_EQ(root.get<double>("v"), v);
  }
}
