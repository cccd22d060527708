#pragma once
// Text from plans and databases as it goes into an output: a CSV cell, Markdown, a terminal line.
// The text is the operator's (a campaign name, a serial, an event message) or a stored value of
// an older database, so it may carry a formula, a link or a terminal escape; each function makes
// it inert for its one destination (docs/reports.md "Text from the plan and the database").
#include <string>
#include <string_view>

namespace nf::bench {

/// CSV: the shortest text that reads back as the same double; undefined (non-finite) values empty.
std::string csvNumber(double v);

/// A CSV cell of free text (RFC 4180 quoting). A cell that a spreadsheet would run as a formula
/// (first character `=`, `+`, `-`, `@`, tab or CR, and the cell not a plain number) gets a leading
/// `'` and quotes, as OWASP's "CSV Injection" page recommends; control characters other than tab,
/// CR and LF become `?`.
std::string csvField(std::string_view text);

/// Free text inside a Markdown line or table cell: every character that could start a Markdown
/// construct (link, image, emphasis, code, HTML, table cell) is escaped, and an `@` cannot
/// complete an e-mail autolink, so no link or image from the text survives rendering.
/// Line breaks become spaces, other control characters `?`.
std::string markdownText(std::string_view text);

/// Text for a terminal: C0 and C1 control characters and DEL become `?`, so stored text cannot
/// move the cursor, change colours or ring the bell.
std::string terminalText(std::string_view text);

/// The position of the first C0 or C1 control character or DEL in `text` (byte offset; a C1
/// character is its UTF-8 form, C2 80..C2 9F), or npos.
std::size_t findControlCharacter(std::string_view text);

}  // namespace nf::bench
