/* ----------------------------------------------------------------------
   pyhidem LAMMPS plugin. SPDX-License-Identifier: GPL-2.0-or-later

   Per-bond reference store, break counter and break log of
   bond_style hidem/beam. See fix_hidem_beam_store.h.
------------------------------------------------------------------------- */

#include "fix_hidem_beam_store.h"

#include "hidem_math.h"
#include "hidem_special.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace HidemMath;

// the overshoot check's mean over a step's breaks counts at least this many
static constexpr int RISE_MINCOUNT = 4;
// beams shorter than this fraction of their particles' mean diameter are warned of
static constexpr double CLOSE_RATIO = 0.5;
static constexpr double BIG_RATIO = 1.0e300;
// special_bonds lj 0 coul 0: a build is forced when a broken pair's gap is
// under this many times the two largest steps a particle can take
static constexpr double REACH_SAFETY = 2.0;

/* ---------------------------------------------------------------------- */

FixHidemBeamStore::FixHidemBeamStore(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), nslot(0), nmax_alloc(0), ref(nullptr), key(nullptr), logfp(nullptr),
    logevery(100), last_flush(-1), overshoot(0.0), rise_sum(0.0), rise_step(0.0), rise_max(0.0),
    ndata_write(0), ndata_header(-1), ndata_read(0), ndata_kept(0), special(nullptr),
    special_due(false), nseen(0)
{
  if (narg != 3) error->all(FLERR, "Illegal fix {} command: it takes no arguments", style);
  if (!atom->molecular) error->all(FLERR, "Fix {} requires an atom style with bonds", style);

  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;
  scalar_flag = 1;
  vector_flag = 1;
  size_vector = 7;
  global_freq = 1;
  extscalar = 1;
  extvector = -1;    // counts extensive, [7] (a ratio) intensive
  extlist = new int[size_vector];
  for (int k = 0; k < size_vector; k++) extlist[k] = 1;
  extlist[6] = 0;
  for (int k = 0; k < NRISE; k++) rise_info[k] = 0.0;
  rise_info[5] = -1.0;
  nevery = 1;
  // a neighbour-list build in the step before a broken beam's particles may
  // touch, where the contact lists leave out 1-2 pairs altogether
  // (special_bonds lj 0 coul 0)
  force_reneighbor = 1;
  next_reneighbor = -1;
  // data files: two header lines (the beam count, the break counts), one section
  wd_header = 2;
  wd_section = 1;
  data_breaks[0] = data_breaks[1] = data_breaks[2] = 0;

  nbreak[0] = nbreak[1] = nbreak[2] = 0;
  nlocal_new[0] = nlocal_new[1] = nlocal_new[2] = 0;
  nstep_breaks = 0;
  nclose = 0;
  close_min = BIG_RATIO;

  nslot = atom->bond_per_atom;
  maxexchange = 1 + nslot * NWIRE;    // Comm sizes its exchange buffers from this
  grow_arrays(atom->nmax);
  special = new HidemSpecial(lmp);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
}

/* ---------------------------------------------------------------------- */

FixHidemBeamStore::~FixHidemBeamStore()
{
  if (modify->get_fix_by_id(id)) {
    atom->delete_callback(id, Atom::GROW);
    atom->delete_callback(id, Atom::RESTART);
  }
  memory->destroy(ref);
  memory->destroy(key);
  delete special;
  delete[] extlist;
  if (logfp) fclose(logfp);
}

/* ---------------------------------------------------------------------- */

int FixHidemBeamStore::setmask()
{
  return PRE_EXCHANGE | PRE_FORCE | END_OF_STEP | POST_RUN;
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::init()
{
  // more bonds per atom than when the store was made (extra/bond/per/atom,
  // a second read_data ...): widen every atom's slots, keeping their data
  if (atom->bond_per_atom != nslot) resize_slots(atom->bond_per_atom);
  check_data_read();
  // for the header of a write_data (written by rank 0 alone, no collective there)
  ndata_write = count_data_records();
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::setup(int)
{
  warn_close_bonds();
  nstep_breaks = 0;
  rise_sum = rise_step = rise_max = 0.0;
  rise_info[5] = -1.0;
}

/* ----------------------------------------------------------------------
   contacts between the particles of beams: at setup, before the neighbour
   lists are built, the broken beams leave the special lists; after a step
   with breaks, the new ones do (see hidem_special.h)
------------------------------------------------------------------------- */

void FixHidemBeamStore::setup_pre_exchange()
{
  special->setup();
  special_due = false;
  nseen = 0;
}

void FixHidemBeamStore::note_break(tagint a, tagint b)
{
  special->note_break(a, b);
}

void FixHidemBeamStore::pre_exchange()
{
  if (special_due && special->mode() == HidemSpecial::REBUILD) {
    special->update(false);
    special_due = false;
  }
}

void FixHidemBeamStore::pre_force(int)
{
  if (special_due && special->mode() == HidemSpecial::FLAGS) {
    special->update(true);
    special_due = false;
  }
}

/* ----------------------------------------------------------------------
   a beam whose rest length is under half its particles' mean diameter:
   the particles overlap (a data file with duplicated or misplaced atoms,
   or the wrong diameters); the run goes on, with a warning at setup
------------------------------------------------------------------------- */

void FixHidemBeamStore::note_close_bond(double ratio)
{
  if (!(ratio < CLOSE_RATIO)) return;
  nclose++;
  if (ratio < close_min) close_min = ratio;
}

void FixHidemBeamStore::warn_close_bonds()
{
  bigint all = 0;
  double cmin = 0.0;
  MPI_Allreduce(&nclose, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  MPI_Allreduce(&close_min, &cmin, 1, MPI_DOUBLE, MPI_MIN, world);
  nclose = 0;
  close_min = BIG_RATIO;
  if (all > 0 && comm->me == 0)
    error->warning(
        FLERR,
        "Bond hidem/beam: {} beam(s) formed between particles closer than half their "
        "mean diameter (closest {:.3g} x the diameter): overlapping particles in the data "
        "file? Their contact force and the beam's rest length are not those of the lattice",
        all, cmin);
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::resize_slots(int newslot)
{
  if (newslot < nslot)
    error->all(FLERR, "Fix {}: bonds per atom decreased from {} to {}", style, nslot, newslot);
  const int nmax = atom->nmax;
  double **old = ref;
  unsigned int **oldkey = key;
  ref = nullptr;
  key = nullptr;
  memory->create(ref, nmax, newslot * NPACK, "hidem/beam:ref");
  memory->create(key, nmax, newslot, "hidem/beam:key");
  for (int i = 0; i < nmax; i++) {
    std::fill(ref[i], ref[i] + newslot * NPACK, 0.0);
    std::fill(key[i], key[i] + newslot, 0u);
    if (old) std::memcpy(ref[i], old[i], sizeof(double) * nslot * NPACK);
    if (oldkey) std::memcpy(key[i], oldkey[i], sizeof(unsigned int) * nslot);
  }
  memory->destroy(old);
  memory->destroy(oldkey);
  nslot = newslot;
  nmax_alloc = nmax;
  maxexchange = 1 + nslot * NWIRE;
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::record_break(const double *rec, int tension_dominated)
{
  nlocal_new[0]++;
  nlocal_new[tension_dominated ? 1 : 2]++;
  if (!logfile.empty()) records.insert(records.end(), rec, rec + NRECORD);
}

/* ----------------------------------------------------------------------
   the rise of the fracture criterion over eps_c L0, in the step it broke, of
   a bond just broken and counted here (info: the first NRISE - 1 values of
   rise_info); summed, and the largest kept, until the end of the step
------------------------------------------------------------------------- */

void FixHidemBeamStore::note_rise(double rise, const double *info)
{
  if (!std::isfinite(rise)) rise = HUGE_VAL;    // not a step that resolves anything
  rise_sum += rise;
  if (rise > rise_info[NRISE - 1]) {
    for (int k = 0; k < NRISE - 1; k++) rise_info[k] = info[k];
    rise_info[NRISE - 1] = rise;
  }
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::sync_counts()
{
  bigint all[3];
  MPI_Allreduce(nlocal_new, all, 3, MPI_LMP_BIGINT, MPI_SUM, world);
  for (int k = 0; k < 3; k++) {
    nbreak[k] += all[k];
    nlocal_new[k] = 0;
  }
  nstep_breaks = all[0];
  if (all[0] > 0 && special->mode() != HidemSpecial::NONE) special_due = true;

  // the mean criterion rise of the step's breaks, fewer than RISE_MINCOUNT
  // counted as that many: a lone beam hit hard in a resolved run does not
  // stop it (a second sum, only in the steps with breaks)
  rise_step = 0.0;
  if (all[0] > 0) {
    double sum = 0.0;
    MPI_Allreduce(&rise_sum, &sum, 1, MPI_DOUBLE, MPI_SUM, world);
    rise_step = sum / static_cast<double>(std::max(all[0], static_cast<bigint>(RISE_MINCOUNT)));
    rise_max = std::max(rise_max, rise_step);
    if (overshoot > 0.0 && rise_step > overshoot) stop_overshoot(all[0]);
  }
  rise_sum = 0.0;
  rise_info[NRISE - 1] = -1.0;
}

/* ----------------------------------------------------------------------
   the beams that broke in this step did so with their criterion risen by
   more than `overshoot` times the threshold in this one step, on average: the
   time step does not resolve their motion. An unstable integration breaks
   beams this way (with the rise growing every step) and would otherwise
   break them all without an error. Collective.
------------------------------------------------------------------------- */

void FixHidemBeamStore::stop_overshoot(bigint nbreaks)
{
  // the break with the largest rise, from the rank that has it
  struct {
    double value;
    int rank;
  } mine = {rise_info[NRISE - 1], comm->me}, top;
  MPI_Allreduce(&mine, &top, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
  MPI_Bcast(rise_info, NRISE, MPI_DOUBLE, top.rank, world);
  if (!logfile.empty()) flush_log();    // the breaks so far stay in the log

  const double dt = update->dt, bound = rise_info[4];
  std::string bound_text = "the beams' Verlet bound is not known (no per-atom mass)";
  if (bound > 0.0)
    bound_text = fmt::format("it is {:.3g} x the beams' Verlet bound of about {:.4g} (a particle "
                             "held by 12 such beams, undamped; damping and contacts lower it)",
                             dt / bound, bound);
  error->all(FLERR,
             "Bond hidem/beam: the {} beams that broke in step {} had their fracture criterion "
             "rise by {:.3g} x eps_c*L0 on average in that one step (counting at least {}; "
             "overshoot limit {}; most: bond {}-{} of type {}, {:.3g} x, criterion {:.3g} x the "
             "threshold): the time step {} is too large for the beams or for the loading; {}. "
             "Use a smaller timestep, or bond_style hidem/beam overshoot off to allow it",
             nbreaks, update->ntimestep, rise_step, RISE_MINCOUNT, overshoot,
             static_cast<bigint>(rise_info[0]), static_cast<bigint>(rise_info[1]),
             static_cast<int>(rise_info[2]), rise_info[5], rise_info[3], dt, bound_text);
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::end_of_step()
{
  sync_counts();
  schedule_rebuild();
  if (!logfile.empty() && update->ntimestep - last_flush >= logevery) flush_log();
}

/* ----------------------------------------------------------------------
   special_bonds lj 0 coul 0: broken beams wait outside the contact lists
   until the next neighbour-list build (their special lists are updated just
   before it). A build is forced in the next step if one of them may then be
   within its pair cutoff: its gap now is under REACH_SAFETY times the two
   largest steps any particle can take, dt |v| + dt^2 |f| / 2m (velocity
   Verlet; the safety covers fixes that move particles otherwise). Checked
   too: no pair that broke before this step touched in it (its contact would
   have been missed; an error, never expected)
------------------------------------------------------------------------- */

void FixHidemBeamStore::schedule_rebuild()
{
  if (neighbor->ago == 0) nseen = 0;    // this step's build took the earlier breaks in
  const size_t npending = special->npending();
  if (!special_due || special->mode() != HidemSpecial::REBUILD) {
    nseen = npending;
    return;
  }
  double **v = atom->v;
  double **f = atom->f;
  const double dt = update->dt;
  double stepmax = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    const double m = atom->rmass ? atom->rmass[i] : atom->mass[atom->type[i]];
    const double vv = std::sqrt(v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    const double ff = std::sqrt(f[i][0] * f[i][0] + f[i][1] * f[i][1] + f[i][2] * f[i][2]);
    stepmax = std::fmax(stepmax, dt * vv + 0.5 * dt * dt * ff / m);
  }
  double reach_old, touch_old, reach_new, touch_new;
  special->gaps(0, nseen, reach_old, touch_old);
  special->gaps(nseen, npending, reach_new, touch_new);
  nseen = npending;
  const double local[3] = {stepmax, -std::fmin(reach_old, reach_new), -touch_old};
  double all[3];
  MPI_Allreduce(local, all, 3, MPI_DOUBLE, MPI_MAX, world);
  if (-all[2] < 0.0)
    error->all(FLERR,
               "Bond hidem/beam: the particles of a beam broken before step {} touched in it "
               "before their contact was in the neighbour list (gap {:.3g} m; a bug of the "
               "rebuild schedule of special_bonds lj 0 coul 0: use coul 1 1 1)",
               update->ntimestep, -all[2]);
  if (-all[1] < REACH_SAFETY * 2.0 * all[0]) next_reneighbor = update->ntimestep + 1;
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::post_run()
{
  sync_counts();
  if (!logfile.empty()) flush_log();
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::open_log(const std::string &file, int every)
{
  if (file.empty()) return;
  const bool append = (file.rfind("+", 0) == 0);
  const std::string name = append ? file.substr(1) : file;
  logevery = std::max(1, every);
  if (name == logfile) return;
  if (comm->me == 0) {
    if (logfp) fclose(logfp);
    logfp = fopen(name.c_str(), append ? "a" : "w");
    if (!logfp) error->one(FLERR, "Bond hidem/beam cannot open break log file {}", name);
    if (!append || ftell(logfp) == 0)
      fprintf(logfp,
              "# hidem/beam break log (SI when units si)\n"
              "# step time tag_lo tag_hi x y z strain dtheta_rad tension_term rotation_term "
              "type dominant\n"
              "# tension_term, rotation_term: dL = L-L0 (max(dL,0) for bond types with "
              "tension positive) and alpha*dtheta over eps_c*L0; dominant: t = tension, "
              "r = rotation\n");
  }
  logfile = name;
  last_flush = update->ntimestep;
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::flush_log()
{
  last_flush = update->ntimestep;
  int nlocal_rec = static_cast<int>(records.size());
  std::vector<int> counts(comm->nprocs), displs(comm->nprocs);
  MPI_Gather(&nlocal_rec, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, world);
  std::vector<double> all;
  int total = 0;
  if (comm->me == 0) {
    for (int p = 0; p < comm->nprocs; p++) {
      displs[p] = total;
      total += counts[p];
    }
    all.resize(std::max(total, 1));
  }
  MPI_Gatherv(records.data(), nlocal_rec, MPI_DOUBLE, all.data(), counts.data(), displs.data(),
              MPI_DOUBLE, 0, world);
  records.clear();
  if (comm->me != 0 || !logfp || total == 0) return;

  const int nrec = total / NRECORD;
  std::vector<int> order(nrec);
  for (int k = 0; k < nrec; k++) order[k] = k;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const double *ra = &all[a * NRECORD], *rb = &all[b * NRECORD];
    if (ra[0] != rb[0]) return ra[0] < rb[0];
    if (ra[1] != rb[1]) return ra[1] < rb[1];
    return ra[2] < rb[2];
  });
  const double dt = update->dt;
  for (int k : order) {
    const double *r = &all[k * NRECORD];
    const auto step = static_cast<bigint>(r[0]);
    // time is the run's time at that step when the time step has not changed
    const double time = update->atime + (step - update->atimestep) * dt;
    fprintf(logfp, "%lld %.10g %lld %lld %.10g %.10g %.10g %.6e %.6e %.6e %.6e %d %c\n",
            (long long) step, time, (long long) r[1], (long long) r[2], r[3], r[4], r[5], r[6],
            r[7], r[8], r[9], static_cast<int>(r[10]), r[8] >= r[9] ? 't' : 'r');
  }
  fflush(logfp);
}

/* ---------------------------------------------------------------------- */

double FixHidemBeamStore::compute_scalar()
{
  return static_cast<double>(nbreak[0]);
}

/* ----------------------------------------------------------------------
   1 = breaks so far, 2 = tension-dominated, 3 = rotation-dominated,
   4 = breaks in the last step, 5 = intact bonds, 6 = all bonds (intact + broken),
   7 = largest mean rise (over the breaks of a step) of the criterion over
   eps_c L0 in the step of the break, in this run
------------------------------------------------------------------------- */

double FixHidemBeamStore::compute_vector(int n)
{
  if (n < 3) return static_cast<double>(nbreak[n]);
  if (n == 3) return static_cast<double>(nstep_breaks);
  if (n == 6) return rise_max;
  // bond counts: every bond sits on one atom with newton_bond on, on both without
  bigint count[2] = {0, 0}, all[2];
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++)
    for (int m = 0; m < atom->num_bond[i]; m++) {
      const int t = atom->bond_type[i][m];
      if (t > 0) count[0]++;
      if (t >= 0) count[1]++;
    }
  MPI_Allreduce(count, all, 2, MPI_LMP_BIGINT, MPI_SUM, world);
  const double scale = force->newton_bond ? 1.0 : 0.5;
  return scale * static_cast<double>(n == 4 ? all[0] : all[1]);
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::grow_arrays(int nmax)
{
  // new rows start zeroed: a zero rest length marks a bond without reference yet
  const int old = ref ? nmax_alloc : 0;
  memory->grow(ref, nmax, nslot * NPACK, "hidem/beam:ref");
  memory->grow(key, nmax, nslot, "hidem/beam:key");
  for (int i = old; i < nmax; i++) clear_row(i);
  nmax_alloc = nmax;
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::copy_arrays(int i, int j, int /*delflag*/)
{
  std::memcpy(ref[j], ref[i], sizeof(double) * nslot * NPACK);
  std::memcpy(key[j], key[i], sizeof(unsigned int) * nslot);
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::clear_row(int i)
{
  std::fill(ref[i], ref[i] + nslot * NPACK, 0.0);
  std::fill(key[i], key[i] + nslot, 0u);
}

/* ----------------------------------------------------------------------
   the three components of unit quaternion q other than its largest, signed
   to make that one positive, into c; returns which one was left out
------------------------------------------------------------------------- */

static unsigned int pack_quat(const double *q, double *c)
{
  int k = 0;
  for (int d = 1; d < 4; d++)
    if (std::fabs(q[d]) > std::fabs(q[k])) k = d;
  const double sign = (q[k] < 0.0) ? -1.0 : 1.0;
  for (int d = 0, n = 0; d < 4; d++)
    if (d != k) c[n++] = sign * q[d];
  return static_cast<unsigned int>(k);
}

/* ----------------------------------------------------------------------
   slot m of atom i from and into its users' layout (NDATA values); the
   partner comes back as its key bits (see TAGBITS)
------------------------------------------------------------------------- */

void FixHidemBeamStore::get_slot(int i, int m, double *s) const
{
  double r0;
  read_ref(i, m, r0, s + QLO, s + QHI, 1);
  s[R0] = r0;
  s[PARTNER] = static_cast<double>(key[i][m] >> 4);
}

void FixHidemBeamStore::put_slot(int i, int m, const double *s)
{
  double *p = &ref[i][m * NPACK];
  if (!(s[R0] > 0.0)) {    // not formed: a zero slot
    std::fill(p, p + NPACK, 0.0);
    key[i][m] = 0u;
    return;
  }
  double q[4];
  unsigned int drop[2];
  for (int e = 0; e < 2; e++) {
    std::copy(s + (e ? QHI : QLO), s + (e ? QHI : QLO) + 4, q);
    qnormalize(q);
    drop[e] = pack_quat(q, p + (e ? PHI : PLO));
  }
  p[0] = s[R0];
  const auto partner = static_cast<unsigned int>(static_cast<tagint>(s[PARTNER])) & TAGBITS;
  key[i][m] = (partner << 4) | (drop[1] << 2) | drop[0];
}

/* ----------------------------------------------------------------------
   slot m of atom i from its restart and exchange values (NWIRE)
------------------------------------------------------------------------- */

void FixHidemBeamStore::put_wire(int i, int m, const double *w)
{
  std::copy(w, w + NPACK, &ref[i][m * NPACK]);
  key[i][m] = static_cast<unsigned int>(w[NPACK]);
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::set_arrays(int i)
{
  clear_row(i);
  // read_data calls this for every atom it made, once their bonds are in
  if (!pending.empty()) apply_pending(i);
}

/* ---------------------------------------------------------------------- */

int FixHidemBeamStore::pack_exchange(int i, double *buf)
{
  const int nb = atom->num_bond[i];
  buf[0] = nb;
  for (int m = 0; m < nb; m++) {
    std::copy(&ref[i][m * NPACK], &ref[i][m * NPACK] + NPACK, &buf[1 + m * NWIRE]);
    buf[1 + m * NWIRE + NPACK] = static_cast<double>(key[i][m]);
  }
  return 1 + nb * NWIRE;
}

/* ---------------------------------------------------------------------- */

int FixHidemBeamStore::unpack_exchange(int nlocal, double *buf)
{
  const int nb = static_cast<int>(buf[0]);
  set_arrays(nlocal);
  for (int m = 0; m < std::min(nb, nslot); m++) put_wire(nlocal, m, &buf[1 + m * NWIRE]);
  return 1 + nb * NWIRE;
}

/* ---------------------------------------------------------------------- */

int FixHidemBeamStore::pack_restart(int i, double *buf)
{
  const int nb = atom->num_bond[i];
  // LAMMPS convention: first value is the length of this fix's chunk
  buf[0] = 2 + nb * NWIRE;
  buf[1] = nb;
  for (int m = 0; m < nb; m++) {
    std::copy(&ref[i][m * NPACK], &ref[i][m * NPACK] + NPACK, &buf[2 + m * NWIRE]);
    buf[2 + m * NWIRE + NPACK] = static_cast<double>(key[i][m]);
  }
  return 2 + nb * NWIRE;
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; k++) m += static_cast<int>(extra[nlocal][m]);
  const int len = static_cast<int>(extra[nlocal][m]);
  const int nb = static_cast<int>(extra[nlocal][m + 1]);
  const double *in = &extra[nlocal][m + 2];
  set_arrays(nlocal);
  int per = (nb > 0) ? (len - 2) / nb : NWIRE;
  const int nk = std::min(nb, nslot);
  if (len - 2 != nb * per) per = -1;
  if (per == NWIRE) {
    for (int k = 0; k < nk; k++) put_wire(nlocal, k, in + k * NWIRE);
  } else if (per == NDATA) {
    // the plugin's layout before packing: whole quaternions, partner as a double
    for (int k = 0; k < nk; k++) put_slot(nlocal, k, in + k * NDATA);
  } else if (per == NDATA_AXES) {
    // an earlier version's layout: each end's axes a, b become its quaternion
    for (int k = 0; k < nk; k++) {
      const double *o = in + k * NDATA_AXES;
      if (!(o[R0] > 0.0)) continue;    // not formed yet: stays zero
      double s[NDATA];
      s[R0] = o[R0];
      s[PARTNER] = o[PARTNER];
      for (int e = 0; e < 2; e++) {
        const double *a = o + (e ? AHI_AXES : ALO_AXES), *b = a + 3;
        double c[3];
        cross3(a, b, c);
        qfromcolumns(a, b, c, s + (e ? QHI : QLO));
      }
      put_slot(nlocal, k, s);
    }
  } else {
    error->one(FLERR,
               "Fix {}: restart file: atom {} has {} values for its {} beams, a layout this "
               "version does not know (written by a newer plugin?)",
               style, atom->tag[nlocal], len - 2, nb);
  }
}

/* ---------------------------------------------------------------------- */

int FixHidemBeamStore::size_restart(int i)
{
  return 2 + atom->num_bond[i] * NWIRE;
}

/* ---------------------------------------------------------------------- */

int FixHidemBeamStore::maxsize_restart()
{
  return 2 + nslot * NWIRE;
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::write_restart(FILE *fp)
{
  // counts were summed at the end of the last step (end_of_step)
  if (comm->me == 0) {
    double list[4] = {3.0, static_cast<double>(nbreak[0]), static_cast<double>(nbreak[1]),
                      static_cast<double>(nbreak[2])};
    int size = 4 * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 4, fp);
  }
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::restart(char *buf)
{
  auto list = reinterpret_cast<double *>(buf);
  const int n = static_cast<int>(list[0]);
  for (int k = 0; k < 3 && k < n; k++) nbreak[k] = static_cast<bigint>(list[k + 1]);
}

/* ---------------------------------------------------------------------- */

double FixHidemBeamStore::memory_usage()
{
  return static_cast<double>(atom->nmax) * nslot * (NPACK * sizeof(double) + sizeof(unsigned int)) +
      records.capacity() * sizeof(double);
}

/* ----------------------------------------------------------------------
   data files. write_data writes every beam (intact and broken) as one line
   of section HidemBeams, "atom1 atom2 type L0 q1w q1x q1y q1z q2w q2x q2y
   q2z": atom1 stores the bond, L0 is its rest length (0: not formed yet,
   taken from the configuration at the next force evaluation), q1 and q2 the
   reference frame of the beam at atom1's and atom2's end (chord, first
   perpendicular, their cross product) in the space frame. bpm/sphere data
   files have no particle orientations (read_data makes them the identity),
   so the frames are written in the space frame, where they stay the same.
   Broken beams have type 0 (LAMMPS's Bonds section leaves them out) and
   identity frames. Values are written in the shortest form that reads back
   to the same double.
------------------------------------------------------------------------- */

bigint FixHidemBeamStore::count_data_records() const
{
  bigint mine = 0, all = 0;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++)
    for (int m = 0; m < atom->num_bond[i]; m++)
      if (force->newton_bond || atom->tag[i] < atom->bond_atom[i][m]) mine++;
  MPI_Allreduce(&mine, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  return all;
}

/* ----------------------------------------------------------------------
   the record of bond slot m of local atom i into row (NDATACOL values);
   0 when the bond is written from its other atom (newton_bond off)
------------------------------------------------------------------------- */

int FixHidemBeamStore::data_record(int i, int m, double *row) const
{
  const tagint self = atom->tag[i], other = atom->bond_atom[i][m];
  if (!force->newton_bond && other < self) return 0;
  const int type = atom->bond_type[i][m];
  double s[NDATA];
  get_slot(i, m, s);
  const bool is_formed = formed(i, m, other);
  row[0] = static_cast<double>(self);
  row[1] = static_cast<double>(other);
  row[2] = type;
  row[3] = is_formed ? s[R0] : 0.0;
  for (int k = 4; k < NDATACOL; k++) row[k] = (k == 4 || k == 8) ? 1.0 : 0.0;
  if (!is_formed || type == 0) return 1;

  const int j = atom->map(other);
  if (j < 0)
    error->one(FLERR,
               "Fix {}: write_data: atom {} of the intact beam {}-{} is neither on this rank nor a "
               "ghost; its reference frame cannot be written (communication cutoff shorter than "
               "the beam?)",
               style, other, self, other);
  // end frames in space: the particle's orientation times the body-frame
  // reference (the lower-tag end's at QLO, the other's at QHI)
  const int ends[2] = {i, j};
  for (int e = 0; e < 2; e++) {
    const bool lower = (atom->tag[ends[e]] < atom->tag[ends[1 - e]]);
    double q[4] = {atom->quat[ends[e]][0], atom->quat[ends[e]][1], atom->quat[ends[e]][2],
                   atom->quat[ends[e]][3]};
    qnormalize(q);
    qmul(q, &s[lower ? QLO : QHI], &row[4 + 4 * e]);
    qnormalize(&row[4 + 4 * e]);
  }
  return 1;
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::write_data_header(FILE *fp, int mth)
{
  if (mth == 0)
    fputs(fmt::format("{} hidem/beam beams\n", ndata_write).c_str(), fp);
  else
    fputs(fmt::format("{} {} {} hidem/beam breaks\n", nbreak[0], nbreak[1], nbreak[2]).c_str(), fp);
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::write_data_section_size(int /*mth*/, int &nx, int &ny)
{
  // the header's count was taken at init; write_data ... noinit skips it
  const bigint all = count_data_records();
  if (all != ndata_write)
    error->all(FLERR,
               "Fix {}: write_data: {} beams now, {} when the header was written (write_data "
               "noinit is not supported with bond_style hidem/beam; use write_data ... nofix for a "
               "file without the beam state)",
               style, all, ndata_write);
  bigint mine = 0;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++)
    for (int m = 0; m < atom->num_bond[i]; m++)
      if (force->newton_bond || atom->tag[i] < atom->bond_atom[i][m]) mine++;
  if (mine > MAXSMALLINT)
    error->one(FLERR, "Fix {}: write_data: too many beams on one rank ({})", style, mine);
  nx = static_cast<int>(mine);
  ny = NDATACOL;
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::write_data_section_pack(int /*mth*/, double **buf)
{
  int n = 0;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++)
    for (int m = 0; m < atom->num_bond[i]; m++) n += data_record(i, m, buf[n]);
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::write_data_section_keyword(int /*mth*/, FILE *fp)
{
  fputs("\nHidemBeams # atom1 atom2 type L0 q1w q1x q1y q1z q2w q2x q2y q2z\n\n", fp);
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::write_data_section(int /*mth*/, FILE *fp, int n, double **buf,
                                           int /*index*/)
{
  std::string text;
  for (int k = 0; k < n; k++) {
    const double *r = buf[k];
    text += fmt::format("{} {} {} {}", static_cast<tagint>(r[0]), static_cast<tagint>(r[1]),
                        static_cast<int>(r[2]), r[3]);
    for (int c = 4; c < NDATACOL; c++) text += fmt::format(" {}", r[c]);
    text += '\n';
    if (text.size() > 65536) {
      fputs(text.c_str(), fp);
      text.clear();
    }
  }
  fputs(text.c_str(), fp);
}

/* ----------------------------------------------------------------------
   read_data FILE add merge fix hidem_beam hidem/beam HidemBeams: the header
   lines (both passes of read_data), then the section (its first pass, when
   the atoms are in but not yet their bonds)
------------------------------------------------------------------------- */

void FixHidemBeamStore::read_data_header(char *line)
{
  const auto words = utils::split_words(line);
  const size_t nw = words.size();
  if (nw == 3 && words[1] == "hidem/beam" && words[2] == "beams") {
    ndata_header = utils::bnumeric(FLERR, words[0], false, lmp);
    if (ndata_header < 0)
      error->all(FLERR, "Fix {}: negative beam count in data file header: {}", style,
                 utils::trim(line));
  } else if (nw == 5 && words[3] == "hidem/beam" && words[4] == "breaks") {
    for (int k = 0; k < 3; k++) data_breaks[k] = utils::bnumeric(FLERR, words[k], false, lmp);
  } else {
    error->all(FLERR, "Fix {}: unknown data file header line: {}", style, utils::trim(line));
  }
}

/* ---------------------------------------------------------------------- */

bigint FixHidemBeamStore::read_data_skip_lines(char *keyword)
{
  if (ndata_header < 0)
    error->all(FLERR,
               "Fix {}: data file section {} without the header line 'N hidem/beam beams': read "
               "it with read_data FILE ... fix {} hidem/beam {}",
               style, keyword, id, keyword);
  return ndata_header;
}

/* ---------------------------------------------------------------------- */

void FixHidemBeamStore::read_data_section(char * /*keyword*/, int n, char *buf, tagint id_offset)
{
  if (!atom->map_style)
    error->all(FLERR, "Fix {}: reading a data file section needs an atom map", style);
  for (int k = 0; k < n; k++) {
    char *next = strchr(buf, '\n');
    if (!next) error->all(FLERR, "Fix {}: data file section ends in mid-line", style);
    *next = '\0';
    parse_data_line(buf, id_offset);
    buf = next + 1;
  }
  if (ndata_read == ndata_header) {
    // the whole section is read: the break counts go on from the file's
    for (int k = 0; k < 3; k++) nbreak[k] += data_breaks[k];
    data_breaks[0] = data_breaks[1] = data_breaks[2] = 0;
  }
}

/* ----------------------------------------------------------------------
   one line of the section: kept, from the point of view of each of its
   atoms that is local here and stores the bond, until that atom has its bonds
------------------------------------------------------------------------- */

void FixHidemBeamStore::parse_data_line(char *line, tagint id_offset)
{
  double v[NDATACOL];
  char *p = line, *end = nullptr;
  for (int c = 0; c < NDATACOL; c++) {
    v[c] = std::strtod(p, &end);
    if (end == p || !std::isfinite(v[c]))
      error->all(FLERR,
                 "Fix {}: data file line '{}' of section HidemBeams: column {} is not a number "
                 "(expected: atom1 atom2 type L0 q1w q1x q1y q1z q2w q2x q2y q2z)",
                 style, utils::trim(line), c + 1);
    p = end;
  }
  const auto self = static_cast<tagint>(v[0]) + id_offset;
  const auto other = static_cast<tagint>(v[1]) + id_offset;
  const int type = static_cast<int>(v[2]);
  if (v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]) || v[2] != type || self <= 0 ||
      other <= 0 || self == other || type < -atom->nbondtypes || type > atom->nbondtypes ||
      !(v[3] >= 0.0))
    error->all(FLERR,
               "Fix {}: data file line '{}' of section HidemBeams: atom IDs, bond type (0 = "
               "broken, 1-{}) or rest length (>= 0) out of range",
               style, utils::trim(line), atom->nbondtypes);
  ndata_read++;
  if (ndata_read > ndata_header)
    error->all(FLERR, "Fix {}: more lines in section HidemBeams than the header's {}", style,
               ndata_header);

  // with newton_bond off the bond is stored on both atoms, each its own record
  const int nends = force->newton_bond ? 1 : 2;
  for (int e = 0; e < nends; e++) {
    const tagint mine = e ? other : self, theirs = e ? self : other;
    const int i = atom->map(mine);
    if (i < 0 || i >= atom->nlocal) continue;
    auto &rec = pending[mine];
    rec.push_back(static_cast<double>(theirs));
    rec.push_back(type);
    rec.push_back(v[3]);
    rec.insert(rec.end(), &v[e ? 8 : 4], &v[e ? 8 : 4] + 4);
    rec.insert(rec.end(), &v[e ? 4 : 8], &v[e ? 4 : 8] + 4);
    if (e == 0) ndata_kept++;
  }
  if (type == 0) atom->nbonds++;    // broken beams are in the bond lists too (every rank)
}

/* ----------------------------------------------------------------------
   local atom i has its bonds from the data file: give each of its records
   its slot (an intact beam: the bond of that partner and type; a broken one:
   a new type-0 bond) and fill the slot's reference in i's body frame
------------------------------------------------------------------------- */

void FixHidemBeamStore::apply_pending(int i)
{
  const tagint self = atom->tag[i];
  auto it = pending.find(self);
  if (it == pending.end()) return;
  const double *q = atom->quat[i];
  if (q[0] != 1.0 || q[1] != 0.0 || q[2] != 0.0 || q[3] != 0.0)
    error->one(FLERR,
               "Fix {}: atom {} has an orientation after read_data; the beam frames of section "
               "HidemBeams are in the space frame and need the identity orientation that "
               "bpm/sphere data files give",
               style, self);

  const std::vector<double> &rec = it->second;
  int *num_bond = atom->num_bond;
  for (size_t r = 0; r < rec.size(); r += NPEND) {
    const auto other = static_cast<tagint>(rec[r]);
    const int type = static_cast<int>(rec[r + 1]);
    int m = -1;
    if (type != 0) {
      for (int k = 0; k < num_bond[i] && m < 0; k++)
        if (atom->bond_atom[i][k] == other && std::abs(atom->bond_type[i][k]) == std::abs(type) &&
            key[i][k] == 0u)
          m = k;
      if (m < 0)
        error->one(FLERR,
                   "Fix {}: data file: beam {}-{} of type {} of section HidemBeams is not in the "
                   "Bonds section",
                   style, self, other, type);
      atom->bond_type[i][m] = type;    // an `off` bond (negative type) stays off
    } else {
      m = num_bond[i];
      if (m >= nslot)
        error->one(FLERR,
                   "Fix {}: data file: atom {} has more than {} intact and broken beams: give "
                   "create_box room for them (bond/per/atom, or extra/bond/per/atom) before "
                   "read_data ... add merge",
                   style, self, nslot);
      atom->bond_type[i][m] = 0;
      atom->bond_atom[i][m] = other;
      num_bond[i]++;
    }
    double s[NDATA] = {0.0};
    const double L0 = rec[r + 2];
    if (L0 > 0.0) {
      s[R0] = L0;
      s[PARTNER] = static_cast<double>(other);
      // identity orientation: the body frame is the space frame
      const bool lower = self < other;
      for (int e = 0; e < 2; e++) {
        double *q = &s[(e == 0) == lower ? QLO : QHI];
        std::copy(&rec[r + 3 + 4 * e], &rec[r + 7 + 4 * e], q);
        qnormalize(q);
      }
    }
    put_slot(i, m, s);
  }
  pending.erase(it);
}

/* ----------------------------------------------------------------------
   after a read_data with section HidemBeams: every line was kept by the
   rank of its atom1, and every kept record found its bond
------------------------------------------------------------------------- */

void FixHidemBeamStore::check_data_read()
{
  if (ndata_read == 0) return;    // the same on every rank: all read every line
  bigint kept = 0, left = 0, mine = pending.empty() ? 0 : 1;
  MPI_Allreduce(&ndata_kept, &kept, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  MPI_Allreduce(&mine, &left, 1, MPI_LMP_BIGINT, MPI_MAX, world);
  const bigint nread = ndata_read, nheader = ndata_header;
  ndata_read = ndata_kept = 0;
  ndata_header = -1;
  pending.clear();
  if (nread != nheader)
    error->all(FLERR, "Fix {}: section HidemBeams had {} lines, its header announced {}", style,
               nread, nheader);
  if (kept != nread)
    error->all(FLERR,
               "Fix {}: {} of the {} beams of data file section HidemBeams name an atom1 that "
               "read_data did not make",
               style, nread - kept, nread);
  if (left)
    error->all(FLERR,
               "Fix {}: beams of data file section HidemBeams were read but their atoms never got "
               "their bonds from read_data",
               style);
}
