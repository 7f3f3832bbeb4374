// Reading a user's text file whole, the one way every reader of io/ does it:
// the folder, unreadable and wrong-encoding cases become one-line InputErrors.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include "quadsmc/io/input_error.h"

namespace quadsmc::io {

/// The bytes of a text file, with a leading UTF-8 byte-order mark removed (editors
/// on Windows write one; it is not part of the first field). Throws InputError for
/// a path that is a folder, a file that cannot be opened or read (the reason from
/// the system), and a UTF-16/UTF-32 file (the byte-order mark tells: save as UTF-8).
/// CRLF line endings are left to the readers, which all accept them.
std::string ReadTextFile(const std::string& path);

/// The same file opened for reading line by line (a reader that streams a long
/// file instead of holding it): the same InputErrors as ReadTextFile, and the
/// stream is placed after a UTF-8 byte-order mark.
std::ifstream OpenTextFile(const std::string& path);

/// Why `path` cannot be read as a file: "is a folder, not a file" or "no such file"
/// (for the message of a reader that also accepts built-in names).
std::string NotAFileReason(const std::string& path);

/// Whether `path` names something that exists / a regular file. Never throws:
/// a name the system cannot even look up (longer than its file-name limit, a
/// typo pasted into a scenario) is absent, so a reader that also accepts
/// built-in names goes on to its name lookup and its one-line error.
bool PathExists(const std::filesystem::path& path);
bool IsRegularFile(const std::filesystem::path& path);
bool IsDirectory(const std::filesystem::path& path);

/// `text` shortened to at most `max_chars` characters for an error message (a
/// 2 MB line of a broken file must not become a 2 MB message).
std::string Excerpt(const std::string& text, std::size_t max_chars = 80);

}  // namespace quadsmc::io
