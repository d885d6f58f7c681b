/* io/xdmf: parallel XDMF 3 + HDF5 time-series writer for ONE mesh block (docs/output.md).
 *
 * Files written in the output directory <dir> for a block <name>:
 *   <name>_mesh.h5        mesh: /coordinates [N,3] float64, /connectivity [C,npc] int64 (0-based
 *                         global output node indices), written once by io_xdmf_create
 *   <name>_<k:06d>.h5     one file per output step k = 0,1,2...: one dataset per field, /<field>,
 *                         [N] or [N,ncomp] (node fields) and [C] or [C,ncomp] (cell fields)
 *   <name>.xdmf           the XDMF index (a temporal collection listing every completed step),
 *                         replaced atomically (write .tmp, fsync, rename) after each step file is
 *                         closed, so an interrupted run leaves every earlier step readable.
 *
 * Parallel layout (collective calls, every rank of util_comm()): rank r owns the output nodes
 * [offset_r, offset_r + n_r) where offset_r = sum of n_q over q < r (MPI_Exscan, computed here),
 * so the caller numbers its owned nodes rank-contiguously; likewise each rank's local cells form
 * the global cell range [coff_r, coff_r + c_r). Connectivity is given in GLOBAL output node
 * indices and may reference nodes owned by other ranks. All data go through HDF5's MPI-IO driver
 * with collective hyperslab writes (H5FD_MPIO_COLLECTIVE).
 *
 * Cell node order is lamina's, which is also XDMF's / VTK's (no permutation is applied):
 *   IO_CELL_TET4   "Tetrahedron"     vertices 0..3
 *   IO_CELL_TET10  "Tetrahedron_10"  vertices 0..3, then mid-edge nodes of the edges
 *                                    (0,1) (1,2) (0,2) (0,3) (1,3) (2,3)   (= VTK_QUADRATIC_TETRA)
 *   IO_CELL_TRI3   "Triangle"        vertices 0..2
 *   IO_CELL_TRI6   "Triangle_6"      vertices 0..2, then mid-edge nodes (0,1) (1,2) (0,2)
 *                                    (= VTK_QUADRATIC_TRIANGLE)
 *
 * Errors: every function returns a util status. Collective functions agree on failure
 * (util_agree), so every rank returns the same non-zero code and no rank is left waiting.
 * HDF5's own error printing is switched off; HDF5 failures are reported as UTIL_ERR_IO naming
 * the file (and the HDF5 cause). Unwritable/uncreatable directory -> UTIL_ERR_IO naming it.
 * Bad arguments (cell type, ncomp, names, out-of-range connectivity, call order) -> UTIL_ERR_INPUT. */
#ifndef LAMINA_IO_XDMF_H
#define LAMINA_IO_XDMF_H

#include <stdint.h>

enum { IO_CELL_TET4 = 0, IO_CELL_TET10 = 1, IO_CELL_TRI3 = 2, IO_CELL_TRI6 = 3 };

typedef struct io_xdmf io_xdmf;

/* Nodes per cell of a cell type (4, 10, 3, 6) and its XDMF TopologyType name; 0 / NULL if the
 * type is unknown. */
int io_xdmf_cell_nodes(int cell_type);
const char *io_xdmf_topology_name(int cell_type);

/* Collective. Creates <dir> if needed (like mkdir -p), writes <dir>/<name>_mesh.h5 and returns a
 * writer positioned at step 0. <name>: letters, digits, '_' and '-' only (used in file names).
 * xyz_owned: 3*nnodes_owned coordinates of this rank's owned nodes (in output order);
 * conn: ncells_local*npc global output node indices. The arrays are copied to the file and not
 * kept. Empty ranks (0 nodes and/or 0 cells) are allowed; NULL pointers are allowed for 0 counts. */
__attribute__((warn_unused_result)) int io_xdmf_create(const char *dir, const char *name, int cell_type, int64_t nnodes_owned,
                   const double *xyz_owned, int64_t ncells_local, const int64_t *conn,
                   io_xdmf **out);

/* Collective. Restart variant: keep the steps 0..first_step-1 already in <dir> (their step files
 * must exist and be complete; their times and fields are read back from them) and continue at
 * step first_step. Later steps of the old run are dropped from the index (their files are
 * overwritten as the new run reaches them). The mesh is written to <name>_mesh.<first_step:06d>.h5
 * so the kept steps keep referencing the mesh they were written with (the node numbering may
 * differ if the rank count changed). first_step = 0 is io_xdmf_create. The XDMF index is
 * rewritten at once, listing the kept steps. */
__attribute__((warn_unused_result)) int io_xdmf_create_restart(const char *dir, const char *name, int cell_type, int64_t nnodes_owned,
                           const double *xyz_owned, int64_t ncells_local, const int64_t *conn,
                           int64_t first_step, io_xdmf **out);

/* Collective. Open the step file <dir>/<name>_<step:06d>.h5 for the solution at time `time`.
 * A static (time-independent) output is one step at time 0. */
__attribute__((warn_unused_result)) int io_xdmf_begin_step(io_xdmf *w, double time);

/* Collective, between begin_step and end_step. Field names: letters, digits, '_', '-', '.',
 * unique within a step, and the same (with the same ncomp) on every rank.
 * ncomp: 1 (Scalar), 3 (Vector), 9 (Tensor, row-major 3x3). Values are interleaved per node/cell:
 * vals[i*ncomp + c]. Node fields cover this rank's owned nodes, cell fields its local cells. */
__attribute__((warn_unused_result)) int io_xdmf_node_field(io_xdmf *w, const char *fname, int ncomp, const double *vals_owned);
__attribute__((warn_unused_result)) int io_xdmf_cell_field(io_xdmf *w, const char *fname, int ncomp, const double *vals_local);
/* Integer scalar fields (region tags, partition ids): stored as int32. */
__attribute__((warn_unused_result)) int io_xdmf_node_field_int(io_xdmf *w, const char *fname, const int *vals_owned);
__attribute__((warn_unused_result)) int io_xdmf_cell_field_int(io_xdmf *w, const char *fname, const int *vals_local);

/* Collective. Close the step file, then rank 0 rewrites <dir>/<name>.xdmf atomically listing
 * every step so far. After it returns 0 the step is durable on disk. */
__attribute__((warn_unused_result)) int io_xdmf_end_step(io_xdmf *w);

/* Collective. Free the writer and set *w = NULL (no-op for NULL). A step begun but not ended is
 * closed and NOT added to the index. Returns the first error met while closing. */
__attribute__((warn_unused_result)) int io_xdmf_close(io_xdmf **w);

/* Queries: number of steps listed in the index, global node and cell counts, and the index path. */
int64_t io_xdmf_num_steps(const io_xdmf *w);
int64_t io_xdmf_num_nodes(const io_xdmf *w);
int64_t io_xdmf_num_cells(const io_xdmf *w);
const char *io_xdmf_index_path(const io_xdmf *w);

/* Restart (docs/running.md "Checkpoint and restart"). io_xdmf_restart_scan, rank 0 only and read-only:
 * whether the steps 0..first_step-1 of block <name> in <dir> are there for io_xdmf_create_restart: missing
 * is the first step whose file is absent, not readable HDF5, without its time or mesh_file attribute, or
 * whose mesh file is absent (-1: none; why says which), last_time the time of step first_step-1;
 * index_steps the steps the index <name>.xdmf lists (-1: no index; io_xdmf_create_restart rewrites it from
 * the step files). UTIL_ERR_INPUT for a bad name. */
typedef struct {
  int64_t index_steps, missing;
  double last_time;
  char index_path[4200], step_path[4200], why[512];
} io_xdmf_restart_info;
__attribute__((warn_unused_result)) int io_xdmf_restart_scan(const char *dir, const char *name, int64_t first_step,
                                                             io_xdmf_restart_info *info);

/* Collective: remove <dir>/<name>_<k:06d>.h5 for k >= first_step (the steps of the run after the checkpoint)
 * and <name>_mesh.<k:06d>.h5 for k > first_step (meshes of later restarts); *removed counts them (rank 0).
 * UTIL_ERR_IO naming a file that cannot be removed. */
__attribute__((warn_unused_result)) int io_xdmf_restart_prune(const char *dir, const char *name, int64_t first_step,
                                                              int64_t *removed);

#endif
