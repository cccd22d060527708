# SQLite store (filled by the database work).
