#include "lab_common.h"

#include "nf/database/pg/conninfo.h"

#include <libpq-fe.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

namespace nf::db::pg {

void requireNoPassword(const std::string& conninfo, const std::string& option) {
  char* err = nullptr;
  PQconninfoOption* opts = PQconninfoParse(conninfo.c_str(), &err);
  const bool secret = holdsSecret(conninfo);
  if (!opts) {
    std::string why = err ? err : "out of memory";
    if (err) PQfreemem(err);
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    // libpq's message quotes the words it could not read, which may be part of a password.
    throw LabError(option + ": not a libpq connection string or URI (" +
                   (secret ? std::string("unparsable; it holds a password, not shown") : why) + ")");
  }
  bool has_password = false;
  bool has_key_password = false;
  for (const PQconninfoOption* o = opts; o->keyword; ++o) {
    const std::string key = o->keyword;
    if (!o->val || !*o->val) continue;
    if (key == "password") has_password = true;
    if (key == "sslpassword") has_key_password = true;
  }
  PQconninfoFree(opts);
  // What libpq reads first; then what it does not read as a password but a person meant as one
  // (holdsSecret: "u:pa/ss@host", "PASSWORD=").
  if (!has_key_password) has_password = has_password || secret;
  if (has_password) {
    throw LabError(option +
                   ": the connection string holds a password; give it in PGPASSFILE (~/.pgpass), a service "
                   "file (PGSERVICEFILE) or PGPASSWORD instead, so it is never stored or shown");
  }
  if (has_key_password) {
    throw LabError(option +
                   ": the connection string holds the client key's password (sslpassword); give it in a service "
                   "file (PGSERVICEFILE) instead, so it is never stored or shown");
  }
}

namespace detail {

LabError labError(const std::string& conninfo, const std::string& what, const std::exception& e) {
  std::string msg = e.what();
  const auto nl = msg.find('\n');
  if (nl != std::string::npos) msg.resize(nl);
  while (!msg.empty() && (msg.back() == ' ' || msg.back() == '\r')) msg.pop_back();
  if (msg.rfind("ERROR:  ", 0) == 0) msg = msg.substr(8);
  return LabError("lab store '" + redactConninfo(conninfo) + "': " + what + ": " + msg);
}

std::string withNetworkTimeouts(const std::string& conninfo, double timeout_s) {
  if (!(timeout_s > 0.0)) return conninfo;
  char* err = nullptr;
  PQconninfoOption* opts = PQconninfoParse(conninfo.c_str(), &err);
  if (!opts) {
    if (err) PQfreemem(err);
    return conninfo;  // connect() reports it, with requireNoPassword's words
  }
  const long s = std::max(1L, std::lround(timeout_s));
  // Without these a lab server that vanishes (a cable pulled, a VPN dropped) keeps a connect or a
  // query waiting for the kernel's TCP timeouts, which are many minutes; the caller's explicit
  // settings win.
  const std::pair<const char*, std::string> defaults[] = {{"connect_timeout", std::to_string(s)},
                                                          {"tcp_user_timeout", std::to_string(s * 1000)},
                                                          {"keepalives", "1"},
                                                          {"keepalives_idle", std::to_string(s)},
                                                          {"keepalives_interval", std::to_string(std::max(1L, s / 3))},
                                                          {"keepalives_count", "3"}};
  std::string out;
  auto add = [&out](const std::string& key, const std::string& value) {
    std::string quoted;
    for (const char ch : value) {
      if (ch == '\\' || ch == '\'') quoted += '\\';
      quoted += ch;
    }
    out += (out.empty() ? "" : " ") + key + "='" + quoted + "'";
  };
  for (const PQconninfoOption* o = opts; o->keyword; ++o) {
    const std::string key = o->keyword;
    if (o->val && *o->val) {
      add(key, o->val);
      continue;
    }
    for (const auto& [name, value] : defaults) {
      if (key == name) add(key, value);
    }
  }
  PQconninfoFree(opts);
  return out;
}

std::unique_ptr<pqxx::connection> connect(const std::string& conninfo, double network_timeout_s) {
  requireNoPassword(conninfo, "lab store '" + redactConninfo(conninfo) + "'");
  try {
    return std::make_unique<pqxx::connection>(withNetworkTimeouts(conninfo, network_timeout_s));
  } catch (const std::exception& e) {
    throw labError(conninfo, "cannot connect", e);
  }
}

int schemaVersionOf(pqxx::connection& c) {
  pqxx::work w(c);
  const pqxx::row exists = w.exec_params1("SELECT to_regclass('schema_version') IS NOT NULL");
  if (!exists[0].as<bool>()) return 0;
  const pqxx::row v = w.exec_params1("SELECT coalesce(max(version), 0) FROM schema_version");
  return v[0].as<int>();
}

std::string num(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "Infinity" : "-Infinity";
  return fmt::format("{:.17g}", v);
}

std::optional<std::string> num(const std::optional<double>& v) {
  if (!v) return std::nullopt;
  return num(*v);
}

double toDouble(const pqxx::field& f) {
  if (f.is_null()) return std::nan("");
  return std::strtod(f.c_str(), nullptr);
}

std::optional<double> toOptDouble(const pqxx::field& f) {
  if (f.is_null()) return std::nullopt;
  return std::strtod(f.c_str(), nullptr);
}

std::string toText(const pqxx::field& f) {
  return f.is_null() ? std::string() : std::string(f.c_str());
}

std::string arrayOf(const std::vector<double>& values) {
  std::string out = "{";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out += ',';
    out += num(values[i]);
  }
  return out + "}";
}

std::string arrayOf(const std::vector<std::int64_t>& values) {
  std::string out = "{";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out += ',';
    out += std::to_string(values[i]);
  }
  return out + "}";
}

std::string arrayOf(const std::vector<std::optional<std::string>>& values) {
  std::string out = "{";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out += ',';
    if (!values[i]) {
      out += "NULL";
      continue;
    }
    // Quoted elements take everything literally but the quote and the backslash.
    out += '"';
    for (const char ch : *values[i]) {
      if (ch == '"' || ch == '\\') out += '\\';
      out += ch;
    }
    out += '"';
  }
  return out + "}";
}

}  // namespace detail
}  // namespace nf::db::pg
