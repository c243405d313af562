#pragma once
// Text placed in HTML (report.html, its verification section): the five characters that HTML
// gives a meaning escaped, so that a body or scenario name cannot open a tag or end an attribute.

#include <string>
#include <string_view>

namespace dmu::common {

// & < > " ' as &amp; &lt; &gt; &quot; &#39;; everything else as it is (UTF-8 passes through).
std::string html_escape(std::string_view text);

}  // namespace dmu::common
