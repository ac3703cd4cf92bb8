!> The SPH pair loop: accelerations, density rates, XSPH velocities, strain rates and the
!> forces the fluid exerts on boundary particles, in a gather formulation (each particle
!> sums over its own neighbours and writes only its own rates), so the loop runs in parallel
!> without races and gives the same result for any number of threads.
!>
!> Momentum (Monaghan 1992):  dv_i/dt = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) grad_i W_ij
!>                                       + viscous terms + boundary forces + g
!> Continuity:                 drho_i/dt = sum_j m_j v_ij . grad_i W_ij  (+ delta-SPH diffusion)
!> Pairs between two boundary particles are never formed (SPHysics).
module sph_forces
  use, intrinsic :: iso_c_binding, only: c_int, c_double, c_float
  use sph_kinds, only: dp, sp
  use sph_state
  use sph_kernels, only: kernel_tables
  use sph_boundaries, only: repulsive_setup, repulsive_acceleration, wall_viscosity_acceleration
  use sph_eos, only: tait_density
  use sph_mdbc, only: mdbc_wall_density, mdbc_u, mdbc_w
  use sph_viscosity, only: sps_update_stress
  use sph_neighbours, only: nl, nl_start, nl_nsph, MAX_LIST
  !$ use omp_lib, only: omp_get_thread_num, omp_get_num_threads
  implicit none
  private
  public :: compute_rates, forces_setup, forces_memory, MAX_NEIGHBOURS
  public :: rate_amax, rate_cmax, rate_sigma, dt_force, dt_sound

  integer, parameter :: MAX_NEIGHBOURS = 512
  ! Length of the pair loop's buffers: MAX_LIST entries would make each buffer a multiple of
  ! 4 KiB long, so that entry k of every buffer fell into the same L1 cache set and the
  ! dozen buffers a loop reads (8-way sets) evicted one another.  56 more entries (7 cache
  ! lines) give each buffer its own sets.
  integer, parameter :: LB = MAX_LIST + 56

  ! statistics of the last evaluation, used for the variable time step
  real(dp) :: rate_amax = 0.0_dp   !< max |a| of fluid particles (gravity included)
  real(dp) :: rate_cmax = 0.0_dp   !< max sound speed of fluid particles
  real(dp) :: rate_sigma = 0.0_dp  !< max over pairs of v_ij.r_ij / (r^2 + eta^2) (signed, >= 0)
  real(dp) :: dt_force = 0.0_dp    !< sqrt(h / max|a|)
  real(dp) :: dt_sound = 0.0_dp    !< h / (c_max + h sigma)

  ! The partner data of the pair loop packed per particle (x, z, u, w, rho, p, m, c: one
  ! 64-byte record), refreshed at each evaluation: a partner's data is then one cache line,
  ! which sph_gather.c transposes into the loop's buffers four partners at a time (vector
  ! gathers from 8 arrays are slow on CPUs whose gathers are microcoded, e.g. AMD Zen 1/2);
  ! likewise the SPS stresses divided by rho (tau/rho^2 with the stored tau = tau/rho),
  ! rec_sps(1:3, i) = (xx, xz, zz), padded to 4 values.
  integer, parameter :: NREC = 8
  interface
    !> rec(:, idx(k)) -> (x, z, u, w, rho, p, m, c)(k), r2(k) the squared distance from
    !> (xi, zi) and jdx(k) = idx(k), k = 1..n, m(k) = 0 unless 1e-18 <= r2(k) < r2max (kept
    !> counts the others); then padded to a multiple of the vector length with partners
    !> that add nothing (zero mass, index self); returns the padded length (sph_gather.c)
    integer(c_int) function sph_gather_partners(n, idx, rec, self, xi, zi, r2max, kept, jdx, r2, &
        x, z, u, w, rho, p, m, c) bind(C, name='sph_gather_partners')
      import :: c_int, c_double
      integer(c_int), value :: n, self
      integer(c_int), intent(in) :: idx(*)
      real(c_double), intent(in) :: rec(*)
      real(c_double), value :: xi, zi, r2max
      integer(c_int), intent(out) :: kept, jdx(*)
      real(c_double), intent(out) :: r2(*), x(*), z(*), u(*), w(*), rho(*), p(*), m(*), c(*)
    end function sph_gather_partners
    !> sph_gather_partners from the single-precision records (sph_gather.c)
    integer(c_int) function sph_gather_partners_sp(n, idx, rec, self, xi, zi, r2max, kept, jdx, r2, &
        x, z, u, w, rho, p, m, c) bind(C, name='sph_gather_partners_sp')
      import :: c_int, c_float
      integer(c_int), value :: n, self
      integer(c_int), intent(in) :: idx(*)
      real(c_float), intent(in) :: rec(*)
      real(c_float), value :: xi, zi, r2max
      integer(c_int), intent(out) :: kept, jdx(*)
      real(c_float), intent(out) :: r2(*), x(*), z(*), u(*), w(*), rho(*), p(*), m(*), c(*)
    end function sph_gather_partners_sp
    !> rec_sps_sp(1:3, idx(k)) -> (a, b, c)(k) in single precision (sph_gather.c)
    subroutine sph_gather_records3_sp(n, idx, rec, a, b, c) bind(C, name='sph_gather_records3_sp')
      import :: c_int, c_float
      integer(c_int), value :: n
      integer(c_int), intent(in) :: idx(*)
      real(c_float), intent(in) :: rec(*)
      real(c_float), intent(out) :: a(*), b(*), c(*)
    end subroutine sph_gather_records3_sp
    !> rec(1:3, idx(k)) -> (a, b, c)(k), rec of 4 fields (sph_gather.c)
    subroutine sph_gather_records3(n, idx, rec, a, b, c) bind(C, name='sph_gather_records3')
      import :: c_int, c_double
      integer(c_int), value :: n
      integer(c_int), intent(in) :: idx(*)
      real(c_double), intent(in) :: rec(*)
      real(c_double), intent(out) :: a(*), b(*), c(*)
    end subroutine sph_gather_records3
  end interface
  real(dp), allocatable :: rec(:, :), rec_sps(:, :)
  ! physics.precision = "mixed": the same records in single precision (32 bytes), the
  ! positions relative to the domain's lower corner (cfg%xmin, cfg%zmin), so that the
  ! rounding of x_i - x_j is that of the position within the domain (case.py bounds the
  ! domain's length to 2^13 particle spacings: the rounding stays under 1e-3 dp)
  real(c_float), allocatable :: rec_sp(:, :), rec_sps_sp(:, :)

  ! the pair loop's accesses to the records, by the kind of its buffers (sph_pair_rates.inc)
  interface own_record
    module procedure own_record_dp, own_record_sp
  end interface
  interface gather_partners
    module procedure gather_partners_dp, gather_partners_sp
  end interface
  interface own_sps
    module procedure own_sps_dp, own_sps_sp
  end interface
  interface gather_sps
    module procedure gather_sps_dp, gather_sps_sp
  end interface

contains

  !> Work arrays of the pair loop (once per particle count and precision; called by the API
  !> set-up): the double or the single-precision records, as cfg%pair_precision asks.
  subroutine forces_setup(n)
    integer, intent(in) :: n
    logical :: mixed
    mixed = (cfg%pair_precision == PRECISION_MIXED)
    if (mixed .and. allocated(rec_sp)) then
      if (size(rec_sp, 2) == n) return
    else if (.not. mixed .and. allocated(rec)) then
      if (size(rec, 2) == n) return
    end if
    if (allocated(rec)) deallocate(rec, rec_sps)
    if (allocated(rec_sp)) deallocate(rec_sp, rec_sps_sp)
    if (mixed) then
      allocate(rec_sp(NREC, n), rec_sps_sp(4, n))
    else
      allocate(rec(NREC, n), rec_sps(4, n))
    end if
  end subroutine forces_setup

  !> Bytes allocated by the work arrays of the pair loop.
  real(dp) function forces_memory() result(bytes)
    bytes = 0.0_dp
    if (allocated(rec)) bytes = bytes + 8.0_dp * (size(rec) + size(rec_sps))
    if (allocated(rec_sp)) bytes = bytes + 4.0_dp * (size(rec_sp) + size(rec_sps_sp))
  end function forces_memory

  !> Evaluate all rates at the current positions. status /= 0 if some particle has more
  !> than MAX_NEIGHBOURS neighbours (particles clumped together: the run is unstable).
  subroutine compute_rates(status, message)
    integer, intent(out) :: status
    character(len=*), intent(out) :: message
    real(dp) :: amax2, cmax, sigma
    integer :: i, worst, tid, nt, ilo, ihi
    logical :: sps, mixed
    status = 0
    message = ''
    amax2 = 0.0_dp
    cmax = 0.0_dp
    sigma = 0.0_dp
    worst = 0
    call forces_setup(ps%n)
    if (cfg%boundary == BC_REPULSIVE) call repulsive_setup()
    if (cfg%boundary == BC_MDBC) call mdbc_wall_density()
    sps = (cfg%viscosity == VISC_LAMINAR_SPS)
    mixed = (cfg%pair_precision == PRECISION_MIXED)
    !$omp parallel private(tid, nt, ilo, ihi) reduction(max: amax2, cmax, sigma, worst)
    !$omp do schedule(static)
    do i = 1, ps%n
      if (mixed) then                           ! single-precision records only
        rec_sp(1, i) = real(ps%x(i) - cfg%xmin, sp); rec_sp(2, i) = real(ps%z(i) - cfg%zmin, sp)
        rec_sp(3, i) = real(ps%u(i), sp); rec_sp(4, i) = real(ps%w(i), sp)
        if (cfg%boundary == BC_MDBC) then
          rec_sp(3, i) = real(mdbc_u(i), sp); rec_sp(4, i) = real(mdbc_w(i), sp)
        end if
        rec_sp(5, i) = real(ps%rho(i), sp); rec_sp(6, i) = real(ps%p(i), sp)
        rec_sp(7, i) = real(ps%mass(i), sp); rec_sp(8, i) = real(ps%cs(i), sp)
        if (sps) then
          rec_sps_sp(1, i) = real(ps%txx(i) / ps%rho(i), sp)
          rec_sps_sp(2, i) = real(ps%txz(i) / ps%rho(i), sp)
          rec_sps_sp(3, i) = real(ps%tzz(i) / ps%rho(i), sp)
          rec_sps_sp(4, i) = 0.0_sp
        end if
      else
        rec(1, i) = ps%x(i); rec(2, i) = ps%z(i); rec(3, i) = ps%u(i); rec(4, i) = ps%w(i)
        if (cfg%boundary == BC_MDBC) then
          rec(3, i) = mdbc_u(i); rec(4, i) = mdbc_w(i)
        end if
        rec(5, i) = ps%rho(i); rec(6, i) = ps%p(i); rec(7, i) = ps%mass(i); rec(8, i) = ps%cs(i)
        if (sps) then
          rec_sps(1, i) = ps%txx(i) / ps%rho(i)
          rec_sps(2, i) = ps%txz(i) / ps%rho(i)
          rec_sps(3, i) = ps%tzz(i) / ps%rho(i)
          rec_sps(4, i) = 0.0_dp                ! padding: 4-wide loads in sph_gather.c
        end if
      end if
    end do
    !$omp end do
    ! The pair loop in one contiguous block of particles per thread (in cell order, so a
    ! compact region whose state the thread has mostly just updated), the blocks cut so
    ! that each holds the same number of list entries: the work of a particle follows its
    ! list, and in a developed flume the particles beside the structure and the walls have
    ! longer lists and more terms than those in the open flume (equal blocks of particles
    ! kept one thread waiting for the other 12-14 % of the step).  Which thread computes a
    ! particle changes nothing in its sums.
    tid = 0
    nt = 1
    !$ tid = omp_get_thread_num()
    !$ nt = omp_get_num_threads()
    ilo = work_split(tid, nt)
    ihi = work_split(tid + 1, nt)
    do i = ilo + 1, ihi
      if (mixed) then
        call particle_rates_mixed(i, amax2, cmax, sigma, worst)
      else
        call particle_rates(i, amax2, cmax, sigma, worst)
      end if
    end do
    !$omp end parallel
    if (worst > 0) then
      status = 3
      write (message, '(a,i0,a,i0,a,es10.3,a,es10.3,a)') 'particle ', ps%id(worst), &
        ' has more than ', MAX_NEIGHBOURS, ' neighbours at (', ps%x(worst), ', ', ps%z(worst), &
        '): particles have clumped together'
      return
    end if
    if (sps) call sps_update_stress()
    rate_amax = sqrt(amax2)
    rate_cmax = cmax
    rate_sigma = sigma
    dt_force = sqrt(cfg%h / max(rate_amax, tiny(1.0_dp)))
    if (cmax > 0.0_dp) then
      dt_sound = cfg%h / (cmax + cfg%h * sigma)
    else
      dt_sound = dt_force
    end if
  end subroutine compute_rates

  !> The particle before which thread t of nt starts its block of the pair loop: the
  !> smallest k with W(k) >= t W(n) / nt, W(k) = OWN_WORK k + (list entries of particles
  !> 1..k), by bisection on the lists' offsets (0 for t = 0, n for t = nt).
  integer function work_split(t, nt) result(k)
    integer, intent(in) :: t, nt
    integer, parameter :: OWN_WORK = 16       ! a particle's own work, in list entries
    real(dp) :: target
    integer :: lo, hi, mid
    if (t <= 0) then
      k = 0; return
    end if
    if (t >= nt) then
      k = ps%n; return
    end if
    target = real(t, dp) / real(nt, dp) * (real(OWN_WORK, dp) * ps%n + real(nl_start(ps%n + 1), dp))
    lo = 0
    hi = ps%n
    do while (lo < hi)
      mid = (lo + hi) / 2
      if (real(OWN_WORK, dp) * mid + real(nl_start(mid + 1), dp) >= target) then
        hi = mid
      else
        lo = mid + 1
      end if
    end do
    k = lo
  end function work_split

  !> Rates of one particle.  Its Verlet list holds the SPH partners (fluid, and dynamic
  !> boundary particles) and then the repulsive wall partners.  The data of the SPH partners
  !> are gathered into contiguous buffers (one cache line per partner, transposed); the
  !> kernel is tabulated, and the pair terms are summed in one vectorised loop per
  !> viscosity, with the option branches outside it.  Body: sph_pair_rates.inc.
  subroutine particle_rates(i, amax2, cmax, sigma, worst)
    integer, parameter :: wp = dp
    include 'sph_pair_rates.inc'
  end subroutine particle_rates

  !> particle_rates with the pair loop in single precision (physics.precision = "mixed"):
  !> 8-wide instead of 4-wide vectors and 32-byte partner records; the sums over the
  !> partners (about 20-50 terms) are single precision, the results go into the double
  !> state, where the time integration stays.
  subroutine particle_rates_mixed(i, amax2, cmax, sigma, worst)
    integer, parameter :: wp = sp
    include 'sph_pair_rates.inc'
  end subroutine particle_rates_mixed

  ! ---- particle i's own data and its partners', in the pair loop's kind

  subroutine own_record_dp(i, x, z, u, w, rho, p, m, c)
    integer, intent(in) :: i
    real(dp), intent(out) :: x, z, u, w, rho, p, m, c
    x = ps%x(i); z = ps%z(i); u = ps%u(i); w = ps%w(i)
    rho = ps%rho(i); p = ps%p(i); m = ps%mass(i); c = ps%cs(i)
  end subroutine own_record_dp

  subroutine own_record_sp(i, x, z, u, w, rho, p, m, c)
    integer, intent(in) :: i
    real(sp), intent(out) :: x, z, u, w, rho, p, m, c
    x = rec_sp(1, i); z = rec_sp(2, i); u = rec_sp(3, i); w = rec_sp(4, i)
    rho = rec_sp(5, i); p = rec_sp(6, i); m = rec_sp(7, i); c = rec_sp(8, i)
  end subroutine own_record_sp

  subroutine gather_partners_dp(n, idx, self, xi, zi, r2max, kept, ns, jdx, r2, x, z, u, w, rho, p, m, c)
    integer, intent(in) :: n, idx(*), self
    real(dp), intent(in) :: xi, zi, r2max
    integer, intent(out) :: kept, ns, jdx(*)
    real(dp), intent(out) :: r2(*), x(*), z(*), u(*), w(*), rho(*), p(*), m(*), c(*)
    ns = sph_gather_partners(n, idx, rec, self, xi, zi, r2max, kept, jdx, r2, x, z, u, w, rho, p, m, c)
  end subroutine gather_partners_dp

  subroutine gather_partners_sp(n, idx, self, xi, zi, r2max, kept, ns, jdx, r2, x, z, u, w, rho, p, m, c)
    integer, intent(in) :: n, idx(*), self
    real(sp), intent(in) :: xi, zi, r2max
    integer, intent(out) :: kept, ns, jdx(*)
    real(sp), intent(out) :: r2(*), x(*), z(*), u(*), w(*), rho(*), p(*), m(*), c(*)
    ns = sph_gather_partners_sp(n, idx, rec_sp, self, xi, zi, r2max, kept, jdx, r2, x, z, u, w, rho, p, m, c)
  end subroutine gather_partners_sp

  subroutine own_sps_dp(i, xx, xz, zz)
    integer, intent(in) :: i
    real(dp), intent(out) :: xx, xz, zz
    xx = rec_sps(1, i); xz = rec_sps(2, i); zz = rec_sps(3, i)
  end subroutine own_sps_dp

  subroutine own_sps_sp(i, xx, xz, zz)
    integer, intent(in) :: i
    real(sp), intent(out) :: xx, xz, zz
    xx = rec_sps_sp(1, i); xz = rec_sps_sp(2, i); zz = rec_sps_sp(3, i)
  end subroutine own_sps_sp

  subroutine gather_sps_dp(n, idx, xx, xz, zz)
    integer, intent(in) :: n, idx(*)
    real(dp), intent(out) :: xx(*), xz(*), zz(*)
    call sph_gather_records3(n, idx, rec_sps, xx, xz, zz)
  end subroutine gather_sps_dp

  subroutine gather_sps_sp(n, idx, xx, xz, zz)
    integer, intent(in) :: n, idx(*)
    real(sp), intent(out) :: xx(*), xz(*), zz(*)
    call sph_gather_records3_sp(n, idx, rec_sps_sp, xx, xz, zz)
  end subroutine gather_sps_sp

end module sph_forces
