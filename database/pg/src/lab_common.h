#pragma once
// Shared by the lab store's schema, publisher and reader: the connection, the one-line errors and
// the text forms of values bound to prepared statements.
#include <pqxx/pqxx>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "nf/database/pg/lab_store.h"

namespace nf::db::pg::detail {

/// "lab store 'URI': WHAT: <first line of the server's or libpq's message>".
LabError labError(const std::string& conninfo, const std::string& what, const std::exception& e);

/// `conninfo` as a key=value string with libpq's connect, TCP user and keepalive timeouts set to
/// about `timeout_s` where it sets none (unchanged when timeout_s <= 0).
std::string withNetworkTimeouts(const std::string& conninfo, double timeout_s);

/// Connects (after requireNoPassword), with withNetworkTimeouts(network_timeout_s); LabError
/// "cannot connect" otherwise. Messages name `conninfo` as given.
std::unique_ptr<pqxx::connection> connect(const std::string& conninfo, double network_timeout_s = 0.0);

/// The schema version in the store, 0 when it has none yet.
int schemaVersionOf(pqxx::connection& c);

/// A double as text that reads back as the same double ("NaN" for NaN).
std::string num(double v);
std::optional<std::string> num(const std::optional<double>& v);
double toDouble(const pqxx::field& f);  ///< NULL reads as NaN, like the SQLite store
std::optional<double> toOptDouble(const pqxx::field& f);
std::string toText(const pqxx::field& f);  ///< NULL reads as ""

/// A PostgreSQL array literal ("{…}") of the values, for `unnest($n::float8[])` and friends: one
/// statement inserts a whole series.
std::string arrayOf(const std::vector<double>& values);
std::string arrayOf(const std::vector<std::int64_t>& values);
std::string arrayOf(const std::vector<std::optional<std::string>>& values);

}  // namespace nf::db::pg::detail
