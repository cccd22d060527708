#pragma once
// The window's every look at its database (src/main_window*.cpp): read-only, and never creating a
// file that is not there, so a file that is not an nfbench database is refused untouched.
#include <QString>

#include "nf/database/store.h"

namespace nf::ui {

inline db::Store openForReading(const QString& path) {
  db::OpenMode mode;
  mode.read_only = true;
  mode.create_if_missing = false;
  return db::Store::open(path.toStdString(), mode);
}

}  // namespace nf::ui
