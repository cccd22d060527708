#pragma once
// The one JSON reader (docs/input-files.md). A SAX pre-pass over the text refuses, naming the
// source and line, what nlohmann's DOM parser would otherwise accept or crash on:
// - nesting deeper than kMaxJsonDepth (100,000 nested '[' overflowed the stack when a message was
//   built from the value), checked at each '[' / '{' before going deeper;
// - a key repeated within one object (the DOM keeps the last silently);
// - a number beyond the range of a double (nlohmann throws out_of_range without a position);
// - invalid JSON, with the line and column.
// Only then is the document built.
#include <string>

#include <nlohmann/json.hpp>

#include "nf/input/input_file.h"

namespace nf::input {

/// Objects and arrays nested deeper than this are refused. The deepest document nfbench reads (a
/// plan with inline parameters) nests 4 levels.
inline constexpr int kMaxJsonDepth = 32;

/// Parse `text`; `source` (a path, or "campaign 3" for a stored plan) starts every message:
/// "<source>:<line>: duplicate key 'durations.fine_s' (first at line 4)".
nlohmann::json parseJson(const std::string& text, const std::string& source);

/// readInputFile(path, what, kMaxConfigFileBytes), then parseJson.
nlohmann::json readJsonFile(const std::string& path, const std::string& what);

/// A value for a message: its JSON text cut to `max_chars` ("[1, 2, 3, ..." for a long array).
std::string jsonExcerpt(const nlohmann::json& value, std::size_t max_chars = 40);

}  // namespace nf::input
