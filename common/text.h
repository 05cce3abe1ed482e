#pragma once
// Text encodings shared by the self-contained HTML reports (eval, calib) and tests.
#include <string>
#include <string_view>

namespace ans {

// Escapes <, >, & and " for HTML text and attribute values.
std::string html_escape(std::string_view s);
// Standard base64 with padding (data: URIs for images inlined in reports).
std::string base64(std::string_view bytes);

}  // namespace ans
