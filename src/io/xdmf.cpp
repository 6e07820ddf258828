// XDMF sidecars for ParaView (XDMF 3 model and format, xdmf.org; see sphark/snapshot.hpp):
//  - <snapshot>.xmf: one unstructured grid whose topology is a Polyvertex of N one-node cells
//    with the connectivity 0..N-1 written out (ParaView's default Xdmf3 reader makes no cells
//    from a Polyvertex without connectivity), geometry and attributes referencing the HDF5
//    datasets by absolute path (resolved the same from any working directory), and the time;
//  - <series>.xmf: a temporal collection that XIncludes the grid of every <series>_NNNN.xmf of
//    the folder up to the current number, rewritten at each snapshot, so a run plays as one
//    time series (a restart that continues the numbering extends it).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <map>
#include <regex>
#include <sstream>

#include "sphark/snapshot.hpp"

namespace sphark {
namespace {

// The XDMF grid of a snapshot (particles as a Polyvertex grid).
std::string XdmfText(const std::string &h5path, PetscInt n, double time,
                     const std::vector<SnapshotField> &fields) {
  std::ostringstream s;
  auto item = [&](const std::string &name, int ncomp) {
    s << "<DataItem Dimensions=\"" << n;
    if (ncomp > 1) s << " " << ncomp;
    s << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5path << ":/PartType0/"
      << name << "</DataItem>";
  };
  s << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n"
    << " <Domain>\n  <Grid Name=\"PartType0\" GridType=\"Uniform\">\n   <Time Value=\""
    << std::setprecision(17) << time << "\"/>\n   <Topology TopologyType=\"Polyvertex\" "
    << "NumberOfElements=\"" << n << "\" NodesPerElement=\"1\">\n    <DataItem Dimensions=\"" << n
    << "\" NumberType=\"Int\" Format=\"XML\">";
  for (PetscInt i = 0; i < n; ++i) s << (i % 16 ? " " : "\n") << i;
  s << "\n    </DataItem>\n   </Topology>\n   <Geometry GeometryType=\"XYZ\">\n    ";
  item("Coordinates", 3);
  s << "\n   </Geometry>\n";
  std::vector<std::pair<std::string, int>> all = {{"Masses", 1}};
  for (const SnapshotField &f : fields) all.push_back({f.name, f.ncomp});
  for (const auto &[name, ncomp] : all) {
    s << "   <Attribute Name=\"" << name << "\" AttributeType=\""
      << (ncomp == 3 ? "Vector" : "Scalar") << "\" Center=\"Node\">\n    ";
    item(name, ncomp);
    s << "\n   </Attribute>\n";
  }
  s << "  </Grid>\n </Domain>\n</Xdmf>\n";
  return s.str();
}

// The temporal collection including the grids of the given sidecars (file names in its folder).
std::string CollectionText(const std::string &series, const std::vector<std::string> &members) {
  std::ostringstream s;
  s << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n <Domain>\n"
    << "  <Grid Name=\"" << series << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const std::string &m : members)
    s << "   <xi:include href=\"" << m << "\" xpointer=\"xpointer(//Xdmf/Domain/Grid)\"/>\n";
  s << "  </Grid>\n </Domain>\n</Xdmf>\n";
  return s.str();
}

// Writes text to path through a temporary file and a rename.
PetscErrorCode WriteText(const std::string &path, const std::string &text) {
  PetscFunctionBeginUser;
  const std::string tmp = path + ".tmp." + std::to_string((long)getpid());
  FILE *f = std::fopen(tmp.c_str(), "w");
  PetscCheck(f, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Cannot create %s", tmp.c_str());
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot write %s (disk full?)", path.c_str());
  }
  PetscFunctionReturn(0);
}

// Rewrites <folder>/<series>.xmf from the sidecars <series>_NNNN.xmf numbered up to `upto`.
PetscErrorCode WriteCollection(const std::filesystem::path &folder, const std::string &series,
                               long upto) {
  PetscFunctionBeginUser;
  namespace fs = std::filesystem;
  const std::regex member(series + "_([0-9]+)\\.xmf");
  std::map<long, std::string> members;
  std::error_code ec;
  for (const fs::directory_entry &e : fs::directory_iterator(folder, ec)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (std::regex_match(name, m, member) && std::stol(m[1].str()) <= upto)
      members[std::stol(m[1].str())] = name;
  }
  std::vector<std::string> list;
  for (const auto &[index, name] : members) list.push_back(name);
  PetscCall(WriteText((folder / (series + ".xmf")).string(), CollectionText(series, list)));
  PetscFunctionReturn(0);
}

}  // namespace

PetscErrorCode XdmfWrite(const std::string &h5path, PetscInt n, double time,
                         const std::vector<SnapshotField> &fields, const std::string &series) {
  PetscFunctionBeginUser;
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path h5 = fs::absolute(h5path, ec);
  PetscCheck(!ec, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Cannot resolve the path %s",
             h5path.c_str());
  const fs::path xmf = fs::path(h5).replace_extension(".xmf");
  PetscCall(WriteText(xmf.string(), XdmfText(h5.lexically_normal().string(), n, time, fields)));
  if (series.empty()) PetscFunctionReturn(0);
  // The snapshot's number: the digits after "<series>_" in its name.
  const std::string stem = xmf.stem().string();
  std::smatch m;
  const std::regex numbered(series + "_([0-9]+)");
  PetscCheck(std::regex_match(stem, m, numbered), PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
             "Snapshot %s is not named %s_NNNN: cannot add it to the series", h5path.c_str(),
             series.c_str());
  PetscCall(WriteCollection(xmf.parent_path(), series, std::stol(m[1].str())));
  PetscFunctionReturn(0);
}

}  // namespace sphark
