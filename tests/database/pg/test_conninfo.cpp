// The one redaction of libpq connection strings, in every form libpq accepts, checked against
// libpq's own parser: what is hidden is exactly the secret, what is shown reads back (through
// PQconninfoParse) as the same options. No server needed.
#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <map>
#include <optional>
#include <string>

#include "nf/database/pg/conninfo.h"
#include "nf/database/pg/lab_store.h"

namespace nf::db::pg {
namespace {

// libpq's reading of a connection string: keyword -> value (set ones only); nothing when libpq
// refuses the string.
std::optional<std::map<std::string, std::string>> libpqOptions(const std::string& conninfo) {
  char* err = nullptr;
  PQconninfoOption* opts = PQconninfoParse(conninfo.c_str(), &err);
  if (err) PQfreemem(err);
  if (!opts) return std::nullopt;
  std::map<std::string, std::string> out;
  for (const PQconninfoOption* o = opts; o->keyword; ++o) {
    if (o->val && *o->val) out[o->keyword] = o->val;
  }
  PQconninfoFree(opts);
  return out;
}

bool isSecretOption(const std::string& key) {
  return key == "password" || key == "sslpassword" || key == "passfile";
}

// The redaction of a string libpq reads: the secret (as libpq decodes it) is gone from the text,
// libpq reads the redacted text with the same options, and every secret option it had reads
// "***" now.
void expectRedactedAsLibpqReadsIt(const std::string& given, const std::string& expected, const std::string& secret) {
  SCOPED_TRACE(given);
  const std::string shown = redactConninfo(given);
  EXPECT_EQ(shown, expected);
  EXPECT_EQ(shown.find(secret), std::string::npos) << shown;
  const auto before = libpqOptions(given);
  const auto after = libpqOptions(shown);
  ASSERT_TRUE(before.has_value()) << "libpq refuses the case itself";
  ASSERT_TRUE(after.has_value()) << "libpq refuses the redacted text " << shown;
  bool had_secret = false;
  for (const auto& [key, value] : *before) {
    if (isSecretOption(key)) {
      had_secret = true;
      EXPECT_EQ(value, secret) << "the case's secret is not what libpq reads as " << key;
      EXPECT_EQ(after->count(key) ? after->at(key) : "", kRedacted) << key;
    } else {
      EXPECT_EQ(after->count(key) ? after->at(key) : "", value) << key << " changed";
    }
  }
  EXPECT_TRUE(had_secret) << "libpq reads no secret in the case";
  for (const auto& [key, value] : *after) EXPECT_TRUE(before->count(key)) << key << " appeared";
}

TEST(Conninfo, UriUserPasswordInBothSchemesAndPercentEncoded) {
  expectRedactedAsLibpqReadsIt("postgresql://u:Zq7secret@host/db", "postgresql://u:***@host/db", "Zq7secret");
  expectRedactedAsLibpqReadsIt("postgres://u:Zq7secret@host:5433/db?sslmode=require",
                               "postgres://u:***@host:5433/db?sslmode=require", "Zq7secret");
  // libpq decodes %40 and %3A: the password is "p@ss:Zq7", and nothing of it may show.
  expectRedactedAsLibpqReadsIt("postgresql://bench-3:p%40ss%3AZq7@labserver/nfbench_lab",
                               "postgresql://bench-3:***@labserver/nfbench_lab", "p@ss:Zq7");
  EXPECT_EQ(redactConninfo("postgresql://bench-3:p%40ss%3AZq7@labserver/nfbench_lab").find("Zq7"), std::string::npos);
  expectRedactedAsLibpqReadsIt("postgresql://u:Zq7secret@h1:5432,h2:5433/db?target_session_attrs=read-write",
                               "postgresql://u:***@h1:5432,h2:5433/db?target_session_attrs=read-write", "Zq7secret");
  expectRedactedAsLibpqReadsIt("postgresql://u:Zq7secret@[::1]:5432/db", "postgresql://u:***@[::1]:5432/db",
                               "Zq7secret");
}

TEST(Conninfo, UriQueryParametersPasswordSslpasswordPassfile) {
  expectRedactedAsLibpqReadsIt("postgresql://host/db?password=Zq7secret&sslmode=require",
                               "postgresql://host/db?password=***&sslmode=require", "Zq7secret");
  expectRedactedAsLibpqReadsIt("postgresql://bench-3@host/db?sslmode=verify-full&sslpassword=Zq7secret",
                               "postgresql://bench-3@host/db?sslmode=verify-full&sslpassword=***", "Zq7secret");
  expectRedactedAsLibpqReadsIt("postgresql://host/db?passfile=/home/lab/Zq7pgpass", "postgresql://host/db?passfile=***",
                               "/home/lab/Zq7pgpass");
  // libpq percent-decodes the keys too: "pass%77ord" is the password.
  expectRedactedAsLibpqReadsIt("postgresql://host/db?pass%77ord=Zq7secret", "postgresql://host/db?pass%77ord=***",
                               "Zq7secret");
  // An encoded value: libpq reads "a&b=Zq7".
  expectRedactedAsLibpqReadsIt("postgresql://host/db?password=a%26b%3DZq7", "postgresql://host/db?password=***",
                               "a&b=Zq7");
}

TEST(Conninfo, KeywordValuePlainQuotedAndEscaped) {
  expectRedactedAsLibpqReadsIt("host=labserver password=Zq7secret dbname=lab", "host=labserver password=*** dbname=lab",
                               "Zq7secret");
  expectRedactedAsLibpqReadsIt("host=labserver password='pa Zq7 ss' dbname=lab",
                               "host=labserver password=*** dbname=lab", "pa Zq7 ss");
  // In quotes a backslash escapes the quote and itself: libpq reads  it's \ Zq7
  expectRedactedAsLibpqReadsIt(R"(password='it\'s \\ Zq7' host=h)", "password=*** host=h", R"(it's \ Zq7)");
  // Unquoted, a backslash escapes the next character (a space here): libpq reads "pa Zq7".
  expectRedactedAsLibpqReadsIt(R"(password=pa\ Zq7 host=h)", "password=*** host=h", "pa Zq7");
  expectRedactedAsLibpqReadsIt("host=h password = Zq7secret port=5432", "host=h password = *** port=5432", "Zq7secret");
  expectRedactedAsLibpqReadsIt("host=h\tsslpassword=Zq7secret\n", "host=h\tsslpassword=***\n", "Zq7secret");
  expectRedactedAsLibpqReadsIt("passfile='/home/lab/Zq7 pass' host=h", "passfile=*** host=h", "/home/lab/Zq7 pass");
}

TEST(Conninfo, StringsLibpqRefusesAreHiddenWhole) {
  // libpq stops the value at the space and refuses "Xw9" (no '='): both halves are the password.
  EXPECT_FALSE(libpqOptions("host=h password=Zq7 Xw9").has_value());
  EXPECT_EQ(redactConninfo("host=h password=Zq7 Xw9"), "host=h password=***");
  EXPECT_EQ(redactConninfo("host=h password=Zq7 Xw9 dbname=lab"), "host=h password=*** dbname=lab");
  EXPECT_EQ(redactConninfo("host=h password='Zq7 unterminated"), "host=h password=***");
  EXPECT_EQ(redactConninfo("host=h PASSWORD=Zq7secret"), "host=h PASSWORD=***");  // libpq: unknown keyword
  EXPECT_EQ(redactConninfo("host=h junk password=Zq7secret"), "host=h junk password=***");
  // A '/' in an unencoded password: libpq reads "u:pa" as host and port. The person meant a password.
  EXPECT_EQ(redactConninfo("postgresql://u:pa/Zq7@host/db"), "postgresql://u:***@host/db");
  // An unencoded '&' in a query password.
  EXPECT_EQ(redactConninfo("postgresql://h/db?password=a&Zq7&sslmode=require"),
            "postgresql://h/db?password=***&sslmode=require");
  EXPECT_EQ(redactConninfo("postgresql://h/db?Password=Zq7secret"), "postgresql://h/db?Password=***");
  // A mistyped scheme is still a URI with a password.
  EXPECT_EQ(redactConninfo("postgresq://u:Zq7secret@h/db"), "postgresq://u:***@h/db");
  // A value that is itself a URI.
  EXPECT_EQ(redactConninfo("dbname=postgresql://u:Zq7secret@h/db host=h"), "dbname=postgresql://u:***@h/db host=h");
}

TEST(Conninfo, NothingToHideIsShownAsItIs) {
  for (const std::string s :
       {"postgresql://bench-3@labserver/nfbench_lab", "postgresql:///nfbench_lab?service=lab",
        "postgresql://labserver:5432/lab?user=me@server&sslmode=require", "postgresql://u@[::1]:5432/db",
        "host=labserver dbname=lab user=bench-3", "nfbench.db", "/var/lib/nfbench/bench 3.db", ""}) {
    EXPECT_EQ(redactConninfo(s), s);
    EXPECT_FALSE(holdsSecret(s)) << s;
  }
}

TEST(Conninfo, HoldsSecretIsEveryPasswordButNotAPassfile) {
  EXPECT_TRUE(holdsSecret("postgresql://u:Zq7@h/db"));
  EXPECT_TRUE(holdsSecret("postgresql://u:pa/Zq7@h/db"));
  EXPECT_TRUE(holdsSecret("postgresql://h/db?sslpassword=Zq7"));
  EXPECT_TRUE(holdsSecret("host=h password='a b'"));
  EXPECT_TRUE(holdsSecret("dbname=postgresql://u:Zq7@h/db"));
  EXPECT_FALSE(holdsSecret("postgresql://h/db?passfile=/home/lab/.pgpass"));
  EXPECT_FALSE(holdsSecret("host=h passfile=/home/lab/.pgpass"));
  EXPECT_FALSE(holdsSecret("postgresql://u:@h/db"));  // an empty password is none
}

TEST(Conninfo, LabConnectionIsLibpqsRule) {
  EXPECT_TRUE(isLabConnection("postgresql://h/db"));
  EXPECT_TRUE(isLabConnection("postgres://h/db"));
  EXPECT_TRUE(isLabConnection("host=h dbname=lab"));
  EXPECT_TRUE(isLabConnection("service=lab"));
  EXPECT_FALSE(isLabConnection("nfbench.db"));
  EXPECT_FALSE(isLabConnection("/tmp/postgresql/x.db"));
  EXPECT_FALSE(isLabConnection(""));
}

std::string refusal(const std::string& conninfo) {
  try {
    requireNoPassword(conninfo, "--to");
  } catch (const LabError& e) {
    return e.what();
  }
  return "";
}

TEST(Conninfo, RefusalsNameTheOptionAndNeverTheSecret) {
  const std::string password =
      "--to: the connection string holds a password; give it in PGPASSFILE (~/.pgpass), a service file "
      "(PGSERVICEFILE) or PGPASSWORD instead, so it is never stored or shown";
  for (const std::string s :
       {"postgresql://u:Zq7secret@h/db", "postgresql://u:p%40Zq7@h/db", "postgresql://h/db?password=Zq7secret",
        "postgresql://h/db?pass%77ord=Zq7secret", "host=h password=Zq7secret", "host=h password='Zq7 secret'",
        "postgresql://u:pa/Zq7@host/db"}) {
    EXPECT_EQ(refusal(s), password) << s;
  }
  const std::string key_password =
      "--to: the connection string holds the client key's password (sslpassword); give it in a service file "
      "(PGSERVICEFILE) instead, so it is never stored or shown";
  EXPECT_EQ(refusal("postgresql://h/db?sslpassword=Zq7secret"), key_password);
  EXPECT_EQ(refusal("host=h sslpassword=Zq7secret"), key_password);
  // libpq's reason would quote "Xw9", the password's second half.
  EXPECT_EQ(refusal("host=h password=Zq7 Xw9"),
            "--to: not a libpq connection string or URI (unparsable; it holds a password, not shown)");
  // Without a secret, libpq's reason is worth showing.
  EXPECT_EQ(refusal("host=h hots=x"),
            "--to: not a libpq connection string or URI (invalid connection option \"hots\")");
  // Accepted: no password, and a passfile (a path, where libpq finds the password itself).
  EXPECT_EQ(refusal("host=labserver dbname=lab user=bench-3"), "");
  EXPECT_EQ(refusal("postgresql://bench-3@labserver/lab?passfile=/home/lab/.pgpass"), "");
  EXPECT_EQ(refusal("host=labserver passfile='/home/lab/my pass'"), "");
}

TEST(Conninfo, AStoredPlanHidesItsPublishTo) {
  const std::string plan = R"({"name": "x", "publish_to": "host=h passfile=/home/lab/Zq7"})";
  const std::string stored = redactPlanJson(plan);
  EXPECT_EQ(stored.find("Zq7"), std::string::npos) << stored;
  EXPECT_NE(stored.find(R"("publish_to": "host=h passfile=***")"), std::string::npos) << stored;
  EXPECT_NE(stored.find(R"("name": "x")"), std::string::npos) << stored;
  // Nothing to hide: the text as given (a stored plan is verbatim).
  const std::string plain = R"({"name":"x","publish_to":"postgresql://b@h/lab"})";
  EXPECT_EQ(redactPlanJson(plain), plain);
  EXPECT_EQ(redactPlanJson("not json"), "not json");
}

}  // namespace
}  // namespace nf::db::pg
