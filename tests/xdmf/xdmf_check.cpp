// xdmf_check FILE.xmf — what the XDMF 3 library (the one ParaView's default Xdmf3 reader is built
// on) makes of an .xmf file: for every unstructured grid, directly in the domain or in a grid
// collection, one line
//   grid NAME time T topology TYPE elements NE nodes_per_element K connectivity C points P
//   attributes A first_connectivity F0 last_connectivity F1
// with the heavy data (HDF5) read, so a reference that does not resolve is an error. Exit status
// 1 if the file cannot be read. Used by tests/script_formats.py.
#include <XdmfAttribute.hpp>
#include <XdmfDomain.hpp>
#include <XdmfGeometry.hpp>
#include <XdmfGridCollection.hpp>
#include <XdmfReader.hpp>
#include <XdmfTime.hpp>
#include <XdmfTopology.hpp>
#include <XdmfTopologyType.hpp>
#include <XdmfUnstructuredGrid.hpp>

#include <cstdio>
#include <exception>

namespace {

void Show(const shared_ptr<XdmfUnstructuredGrid> &g, const char *where) {
  shared_ptr<XdmfTopology> top = g->getTopology();
  shared_ptr<XdmfGeometry> geo = g->getGeometry();
  top->read();
  geo->read();
  for (unsigned i = 0; i < g->getNumberAttributes(); ++i) g->getAttribute(i)->read();
  const double t = g->getTime() ? g->getTime()->getValue() : -1;
  const unsigned size = top->getSize();
  std::printf("%s grid %s time %.17g topology %s elements %u nodes_per_element %u connectivity %u "
              "points %u attributes %u first_connectivity %ld last_connectivity %ld\n",
              where, g->getName().c_str(), t, top->getType()->getName().c_str(),
              top->getNumberElements(), top->getType()->getNodesPerElement(), size,
              geo->getNumberPoints(), g->getNumberAttributes(),
              size ? (long)top->getValue<long>(0) : -1L,
              size ? (long)top->getValue<long>(size - 1) : -1L);
}

}  // namespace

int main(int argc, char **argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: xdmf_check FILE.xmf\n");
    return 2;
  }
  try {
    shared_ptr<XdmfReader> reader = XdmfReader::New();
    shared_ptr<XdmfDomain> domain = shared_dynamic_cast<XdmfDomain>(reader->read(argv[1]));
    if (!domain) {
      std::fprintf(stderr, "xdmf_check: %s has no domain\n", argv[1]);
      return 1;
    }
    for (unsigned i = 0; i < domain->getNumberUnstructuredGrids(); ++i)
      Show(domain->getUnstructuredGrid(i), "domain");
    for (unsigned c = 0; c < domain->getNumberGridCollections(); ++c) {
      shared_ptr<XdmfGridCollection> col = domain->getGridCollection(c);
      std::printf("collection %s type %s grids %u\n", col->getName().c_str(),
                  col->getType() == XdmfGridCollectionType::Temporal() ? "Temporal" : "other",
                  col->getNumberUnstructuredGrids());
      for (unsigned i = 0; i < col->getNumberUnstructuredGrids(); ++i)
        Show(col->getUnstructuredGrid(i), "collection");
    }
  } catch (std::exception &e) {
    std::fprintf(stderr, "xdmf_check: %s\n", e.what());
    return 1;
  } catch (...) {
    std::fprintf(stderr, "xdmf_check: cannot read %s\n", argv[1]);
    return 1;
  }
  return 0;
}
