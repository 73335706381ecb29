// The PostgreSQL schema of PostgresStore, created and migrated by the service itself.
// quell_schema_version has one row per applied migration; migration N -> N+1 runs in one
// transaction under an advisory lock, so that replicas starting at once migrate once.
#pragma once

#include "pg_connection.hpp"

namespace quell::store::pg {

/// The schema version this build writes.
int latest_schema_version();

/// Brings the database to latest_schema_version(). Throws StorageError when a statement fails
/// or when the database is newer than this build (its data would be misread).
void migrate(Pool& pool);

}  // namespace quell::store::pg
