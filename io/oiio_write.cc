#include "oiio_write.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include "nfp/core/error.h"

namespace nfp::io::internal {

void WriteImageAtomic(const std::filesystem::path& path, const OIIO::ImageSpec& spec,
                      OIIO::TypeDesc format, const void* pixels) {
  const std::string file = path.string();
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  const std::filesystem::path tmp =
      dir / ("." + path.filename().string() + ".tmp" + path.extension().string());
  auto fail = [&](const std::string& rule) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw Error({.file = file, .rule = rule});
  };

  auto out = OIIO::ImageOutput::create(tmp.string());
  if (!out) fail("OpenImageIO cannot create a writer: " + OIIO::geterror());
  if (!out->open(tmp.string(), spec)) fail("OpenImageIO open failed: " + out->geterror());
  if (!out->write_image(format, pixels)) {
    const std::string message = out->geterror();
    out->close();
    fail("OpenImageIO write_image failed: " + message);
  }
  if (!out->close()) fail("OpenImageIO close failed: " + out->geterror());
  out.reset();

  // OpenImageIO does not fsync; do it so the rename cannot expose a file
  // whose contents are not yet on disk.
  const int fd = ::open(tmp.c_str(), O_RDONLY);
  if (fd < 0) fail(std::string("open of the temporary failed: ") + std::strerror(errno));
  const bool synced = ::fsync(fd) == 0;
  const int sync_errno = errno;
  ::close(fd);
  if (!synced) fail(std::string("fsync failed: ") + std::strerror(sync_errno));

  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) fail("rename from " + tmp.string() + " failed: " + ec.message());
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);  // best effort: some filesystems refuse fsync on directories
    ::close(dfd);
  }
}

}  // namespace nfp::io::internal
