#include <gtest/gtest.h>

#include "dmu/common/html_text.hpp"

namespace {

using dmu::common::html_escape;

TEST(HtmlText, TheFiveMeaningfulCharactersAreEscaped) {
  EXPECT_EQ(html_escape(R"(<b a="1" c='2'>&</b>)"),
            "&lt;b a=&quot;1&quot; c=&#39;2&#39;&gt;&amp;&lt;/b&gt;");
}

TEST(HtmlText, OtherTextPassesAsItIs) {
  EXPECT_EQ(html_escape(""), "");
  EXPECT_EQ(html_escape("robot.tool x wall-3, 12.5 mm"), "robot.tool x wall-3, 12.5 mm");
  EXPECT_EQ(html_escape("Ø 4 mm cône"), "Ø 4 mm cône");  // UTF-8 bytes untouched
  // An entity in the input is text, not markup: escaped again.
  EXPECT_EQ(html_escape("&times;"), "&amp;times;");
}

}  // namespace
