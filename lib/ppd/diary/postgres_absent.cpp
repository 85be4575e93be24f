// ppd built without libpq: a PostgreSQL location is refused with the reason.
#include "backend.hpp"

namespace ppd::diary {

std::unique_ptr<DiaryBackend> openPostgres(const std::string& uri, Diary::Mode) {
  (void)uri;  // never in the message: it may hold a password
  throw DiaryError(DiaryError::Kind::CannotOpen,
                   "this ppd was built without PostgreSQL (libpq; Debian: libpq-dev): a postgresql:// diary "
                   "cannot be opened");
}

}  // namespace ppd::diary
