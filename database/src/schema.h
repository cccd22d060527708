#pragma once
// Schema migrations: kMigrations[v] takes a database from user_version v to v + 1. A new file is
// created by running all of them, so a fresh file and a migrated one have the same schema text.
#include <array>

#include "nf/database/store.h"

namespace nf::db::detail {

extern const std::array<const char*, kSchemaVersion> kMigrations;

}  // namespace nf::db::detail
