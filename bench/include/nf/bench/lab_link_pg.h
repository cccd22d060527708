#pragma once
// The PostgreSQL lab store behind nf::bench's LabLink (nf/bench/lab_link.h): libpq's checks and
// redaction (nf/database/pg/conninfo.h) and db::pg::BackgroundPublisher. Target nf::bench_lab;
// the programs call setLabLink(postgresLabLink()) at start-up.
#include <memory>

#include "nf/bench/lab_link.h"

namespace nf::bench {

std::shared_ptr<const LabLink> postgresLabLink();

}  // namespace nf::bench
