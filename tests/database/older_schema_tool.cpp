// older_schema_tool FILE VERSION PLAN.json [wal]: writes an nfbench database at an older schema
// version (older_schema.h) whose campaign has the plan in PLAN.json, for the command-line test of
// reading and migrating one (cli_db_older.sh); older_schema_tool --current prints this build's
// schema version.
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iostream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "older_schema.h"

int main(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "--current") {
    std::cout << nf::db::kSchemaVersion << "\n";
    return 0;
  }
  if (argc < 4 || argc > 5) {
    std::cerr << "usage: older_schema_tool FILE VERSION PLAN.json [wal]\n";
    return 2;
  }
  try {
    std::ifstream plan(argv[3]);
    const std::string plan_json((std::istreambuf_iterator<char>(plan)), std::istreambuf_iterator<char>());
    if (!plan) throw std::runtime_error(std::string(argv[3]) + ": cannot read it");
    nf::db::testing::writeAtSchemaVersion(argv[1], std::atoi(argv[2]), plan_json,
                                          argc == 5 && std::string(argv[4]) == "wal");
  } catch (const std::exception& e) {
    std::cerr << "older_schema_tool: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
