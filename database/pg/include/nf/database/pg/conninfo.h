#pragma once
// libpq connection strings as nfbench shows, stores and checks them (docs/lab-store.md
// "Credentials"). Everything that may print, log or store a connection string passes it through
// redactConninfo() first, so that a password never reaches a terminal, a plan stored in a
// database, an event or an error message. No Qt; the checks use libpq's own parser.
#include <string>

namespace nf::db::pg {

/// The text that replaces a secret value.
inline constexpr const char* kRedacted = "***";

/// Whether `db` is a connection string by libpq's own rule (libpq's recognized_connection_string):
/// a postgresql:// or postgres:// URI, or a keyword/value string (it holds a '='). Says nothing of
/// whether it is a valid one: requireNoPassword() checks that.
bool isLabConnection(const std::string& db);

/// `conninfo` with every secret value replaced by kRedacted, in the form it was given: the
/// password of a URI's user:password@ (percent-encoded or not), the values of the URI query
/// parameters and the keywords password, sslpassword and passfile (query keys percent-decoded),
/// and of any keyword that contains "pass" in any case. The scan errs on the side of hiding: on a
/// string libpq cannot parse, a URI's user information reaches to its last '@', and an unquoted
/// value to the next `keyword=` (so `password=pa ss` hides "pa ss", which libpq would not parse).
/// Any other text is returned as it is.
std::string redactConninfo(const std::string& conninfo);

/// Whether redactConninfo() hides anything but a passfile (a path, not a secret itself): a
/// password or sslpassword in any spelling, or a user:password@ in a URI.
bool holdsSecret(const std::string& conninfo);

/// A campaign plan's JSON text as a campaign row stores it: its top-level "publish_to" through
/// redactConninfo(), so that a stored plan (in the bench's file and in the lab store) shows no more
/// than an error message would. The text unchanged when there is nothing to hide, or when it is not
/// a JSON object.
std::string redactPlanJson(const std::string& plan_json);

}  // namespace nf::db::pg
