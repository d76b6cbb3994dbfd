// Validation of an HDF5 file's global heap collections before libhdf5 reads a variable-length
// string from them.
//
// Why: libhdf5 1.10 (Debian 12) trusts the object table of a global heap collection ("GCOL"):
// an object size larger than its collection makes H5HG_read copy past the collection (a 64 MB
// over-read was found by fuzz_h5), and a free-space object of size 0 makes the collection
// parser loop forever. Every variable-length string attribute (what h5py and H5MD writers use)
// lives in such a collection, so before the first one is read the file's collections are
// parsed here with every size bounded by the collection and the file (docs/formats.md,
// "Damaged files").
//
// Not covered: a heap index inside an attribute's own bytes that points past the collection's
// object table (libhdf5 1.10 checks it only by assertion); that needs the object-header parser
// that only libhdf5 has.
#pragma once
#include <string>

namespace gx {

// Parses every global heap collection of the file (found by its signature; the superblock gives
// the size of lengths). Throws InputError(path, "global heap at byte B: ... (damaged file)") when a
// collection runs past the end of the file or an object past its collection. Each file (path,
// size, modification time) is checked once per process; thread-safe.
void check_global_heaps(const std::string& path);

}  // namespace gx
