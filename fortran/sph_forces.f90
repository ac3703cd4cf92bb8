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
  use sph_kernels, only: kernel_tables, kernel_tables_sp
  use sph_boundaries, only: repulsive_acceleration, wall_viscosity_acceleration
  use sph_eos, only: tait_density
  use sph_viscosity, only: sps_update_stress
  use sph_neighbours, only: nl, nl_start, nl_nsph, MAX_LIST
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
    !> rec(:, idx(k)) -> (x, z, u, w, rho, p, m, c)(k), k = 1..n (sph_gather.c)
    subroutine sph_gather_records(n, idx, rec, x, z, u, w, rho, p, m, c) bind(C, name='sph_gather_records')
      import :: c_int, c_double
      integer(c_int), value :: n
      integer(c_int), intent(in) :: idx(*)
      real(c_double), intent(in) :: rec(*)
      real(c_double), intent(out) :: x(*), z(*), u(*), w(*), rho(*), p(*), m(*), c(*)
    end subroutine sph_gather_records
    !> rec_sp(:, idx(k)) -> (x, z, u, w, rho, p, m, c)(k) in single precision (sph_gather.c)
    subroutine sph_gather_records_sp(n, idx, rec, x, z, u, w, rho, p, m, c) bind(C, name='sph_gather_records_sp')
      import :: c_int, c_float
      integer(c_int), value :: n
      integer(c_int), intent(in) :: idx(*)
      real(c_float), intent(in) :: rec(*)
      real(c_float), intent(out) :: x(*), z(*), u(*), w(*), rho(*), p(*), m(*), c(*)
    end subroutine sph_gather_records_sp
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
  real(c_float), allocatable :: rec_sp(:, :)

contains

  !> Work arrays of the pair loop (once per particle count; called by the API set-up).
  subroutine forces_setup(n)
    integer, intent(in) :: n
    if (allocated(rec)) then
      if (size(rec, 2) == n) return
      deallocate(rec, rec_sps, rec_sp)
    end if
    allocate(rec(NREC, n), rec_sps(4, n), rec_sp(NREC, n))
  end subroutine forces_setup

  !> Bytes allocated by the work arrays of the pair loop.
  real(dp) function forces_memory() result(bytes)
    bytes = 0.0_dp
    if (allocated(rec)) bytes = 8.0_dp * (size(rec) + size(rec_sps)) + 4.0_dp * size(rec_sp)
  end function forces_memory

  !> Evaluate all rates at the current positions. status /= 0 if some particle has more
  !> than MAX_NEIGHBOURS neighbours (particles clumped together: the run is unstable).
  subroutine compute_rates(status, message)
    integer, intent(out) :: status
    character(len=*), intent(out) :: message
    real(dp) :: amax2, cmax, sigma
    integer :: i, worst
    logical :: sps, mixed
    status = 0
    message = ''
    amax2 = 0.0_dp
    cmax = 0.0_dp
    sigma = 0.0_dp
    worst = 0
    call forces_setup(ps%n)
    sps = (cfg%viscosity == VISC_LAMINAR_SPS)
    ! the single-precision pair loop covers what case.py allows it for: artificial viscosity,
    ! dynamic boundaries, no density diffusion
    mixed = (cfg%pair_precision == PRECISION_MIXED) .and. (cfg%viscosity == VISC_ARTIFICIAL) .and. &
            (cfg%boundary == BC_DYNAMIC) .and. (cfg%diffusion /= DIFFUSION_MOLTENI)
    !$omp parallel
    !$omp do schedule(static)
    do i = 1, ps%n
      rec(1, i) = ps%x(i); rec(2, i) = ps%z(i); rec(3, i) = ps%u(i); rec(4, i) = ps%w(i)
      rec(5, i) = ps%rho(i); rec(6, i) = ps%p(i); rec(7, i) = ps%mass(i); rec(8, i) = ps%cs(i)
      if (mixed) then
        rec_sp(1, i) = real(ps%x(i) - cfg%xmin, sp); rec_sp(2, i) = real(ps%z(i) - cfg%zmin, sp)
        rec_sp(3:8, i) = real(rec(3:8, i), sp)
      end if
      if (sps) then
        rec_sps(1, i) = ps%txx(i) / ps%rho(i)
        rec_sps(2, i) = ps%txz(i) / ps%rho(i)
        rec_sps(3, i) = ps%tzz(i) / ps%rho(i)
        rec_sps(4, i) = 0.0_dp                ! padding: 4-wide loads in sph_gather.c
      end if
    end do
    !$omp end do
    !$omp do schedule(dynamic, 128) reduction(max: amax2, cmax, sigma, worst)
    do i = 1, ps%n
      if (mixed) then
        call particle_rates_mixed(i, amax2, cmax, sigma, worst)
      else
        call particle_rates(i, amax2, cmax, sigma, worst)
      end if
    end do
    !$omp end do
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

  !> Rates of one particle.  Its Verlet list holds the SPH partners (fluid, and dynamic
  !> boundary particles) and then the repulsive wall partners.  The data of the SPH partners
  !> are gathered into contiguous buffers (one cache line per partner, transposed); the
  !> kernel is tabulated, and the pair terms are summed in one vectorised loop per
  !> viscosity, with the option branches outside it.
  subroutine particle_rates(i, amax2, cmax, sigma, worst)
    integer, intent(in) :: i
    real(dp), intent(inout) :: amax2, cmax, sigma
    integer, intent(inout) :: worst
    real(dp) :: r2s(LB), fs(LB), ws(LB), vols(LB)
    real(dp) :: xs(LB), zs(LB), us(LB), wsv(LB), rhos(LB), ps_(LB)
    real(dp) :: ms(LB), css(LB), txs(LB), txzs(LB), tzs(LB)
    integer :: jw(LB)
    real(dp) :: rxw(LB), rzw(LB), r2w(LB), fw(LB), wwall(LB)
    integer :: ns, nw, nl0, ntot, k, j, ki
    real(dp) :: xi, zi, ui, wi, rhoi, pi_, ci, mi, h, eta2, four_h2, irhoi2
    real(dp) :: rx, rz, r2, dvx, dvz, vr, mj, fk, pfac, mu, pij, lam, c_av, c_lam
    real(dp) :: ax, az, drho, sig, uxs, wxs, dudx, dudz, dwdx, dwdz, volj, rhobar
    real(dp) :: fxk, fzk, a2, l11, l12, l21, l22, m11, det, pj2, pgrad, c_diff
    real(dp) :: wtx, wtz, gt, gn, rt, gx, gz
    real(dp) :: txi, txzi, tzi, rsum, dinv, d2, rj2, dall
    real(dp) :: sw, spw, srw, pten, gax, gaz, wk, pw
    logical :: fluid_i, repulsive, sps

    ki = ps%kind(i)
    if (ki == INACTIVE) then
      ps%ax(i) = 0.0_dp; ps%az(i) = 0.0_dp; ps%drho(i) = 0.0_dp
      ps%ux(i) = 0.0_dp; ps%wx(i) = 0.0_dp; ps%fx(i) = 0.0_dp; ps%fz(i) = 0.0_dp
      return
    end if
    fluid_i = (ki == FLUID)
    repulsive = (cfg%boundary == BC_REPULSIVE)
    sps = (cfg%viscosity == VISC_LAMINAR_SPS) .and. fluid_i
    h = cfg%h
    eta2 = 0.01_dp * h * h
    four_h2 = 4.0_dp * h * h
    xi = ps%x(i); zi = ps%z(i); ui = ps%u(i); wi = ps%w(i)
    rhoi = ps%rho(i); ci = ps%cs(i); mi = ps%mass(i); pi_ = ps%p(i)
    irhoi2 = 1.0_dp / (rhoi * rhoi)

    nl0 = nl_start(i)
    ntot = nl_start(i + 1) - nl0
    ns = nl_nsph(i)
    if (ntot >= MAX_LIST - 1) worst = max(worst, i)     ! the list was cut: clumping

    ! ---- gather the SPH partners' records into contiguous buffers (sph_gather.c)
    call sph_gather_records(ns, nl(nl0 + 1:nl0 + ns), rec, xs, zs, us, wsv, rhos, ps_, ms, css)
    if (sps) call sph_gather_records3(ns, nl(nl0 + 1:nl0 + ns), rec_sps, txs, txzs, tzs)

    ! ---- wall partners within 2h (repulsive boundaries)
    nw = 0
    do k = ns + 1, ntot
      j = nl(nl0 + k)
      rx = xi - ps%x(j)
      rz = zi - ps%z(j)
      r2 = rx * rx + rz * rz
      if (r2 >= four_h2 .or. r2 < 1.0e-18_dp) cycle
      nw = nw + 1
      jw(nw) = j; rxw(nw) = rx; rzw(nw) = rz; r2w(nw) = r2
    end do

    ! ---- squared distances, and zero mass for the partners beyond 2h (or coincident), so
    !      that they add nothing; then the kernel's F and W
    !$omp simd private(rx, rz, r2)
    do k = 1, ns
      rx = xi - xs(k)
      rz = zi - zs(k)
      r2 = rx * rx + rz * rz
      r2s(k) = r2
      ms(k) = merge(ms(k), 0.0_dp, (r2 < four_h2) .and. (r2 >= 1.0e-18_dp))
    end do
    call kernel_tables(cfg%kernel, h, ns, r2s, fs, ws)
    if (ns > MAX_NEIGHBOURS) then
      if (count(ms(1:ns) > 0.0_dp) > MAX_NEIGHBOURS) worst = max(worst, i)
    end if

    ! Wall-tangential gradient correction next to repulsive walls.  Their single layer of
    ! particles leaves the fluid's kernel support truncated, so fluid beside a vertical
    ! wall feels only part of the hydrostatic pressure gradient along the wall and sinks.
    ! The pressure-gradient part of the momentum equation is renormalised along the wall
    ! tangent t of the nearest wall particle (a one-directional kernel gradient correction,
    ! Bonet & Lok 1999): grad W -> grad W + (1/M_tt - 1) (grad W . t) t,
    ! M_tt = sum_j V_j (x_j - x_i).t (grad_i W_ij . t).  The normal direction is left to the
    ! repulsive force.
    l11 = 1.0_dp; l12 = 0.0_dp; l21 = 0.0_dp; l22 = 1.0_dp
    if (cfg%gradient_correction .and. fluid_i .and. nw > 0) then
      k = minloc(r2w(1:nw), 1)
      wtx = ps%nz(jw(k))
      wtz = -ps%nx(jw(k))
      m11 = 0.0_dp
      gt = 0.0_dp
      gn = 0.0_dp
      !$omp simd private(volj, rt) reduction(+: m11, gt, gn)
      do k = 1, ns
        volj = ms(k) / rhos(k)
        rt = (xi - xs(k)) * wtx + (zi - zs(k)) * wtz
        m11 = m11 - volj * fs(k) * rt**2
        gt = gt + volj * fs(k) * rt
        gn = gn + volj * fs(k) * ((xi - xs(k)) * wtz - (zi - zs(k)) * wtx)
      end do
      ! only where the support is cut by the wall, not along it (free surface, corners):
      ! the kernel-gradient sum then points along the wall normal
      if (m11 > 0.3_dp .and. m11 < 1.0_dp .and. abs(gt) < 0.25_dp * abs(gn)) then
        det = 1.0_dp / m11 - 1.0_dp
        ! L = I + det t t^T
        l11 = 1.0_dp + det * wtx * wtx
        l12 = det * wtx * wtz
        l21 = l12
        l22 = 1.0_dp + det * wtz * wtz
      end if
    end if

    ! ---- SPH sums: pressure, continuity and viscosity in one loop per viscosity (with
    !      artificial viscosity XSPH as well; the SPS terms and, for laminar viscosity,
    !      XSPH in loops of their own, which keep the loops' variables in registers).
    ! Momentum: p_i/rho_i^2 + p_j/rho_j^2 = (p_j - p_i)/rho_j^2 + p_i (1/rho_i^2 + 1/rho_j^2):
    ! the gradient part gets the corrected kernel gradient, the part that keeps particles
    ! evenly spaced (zero for a full, uniform neighbourhood) the plain one.  One division
    ! per pair gives 1/rho_j^2, 1/(r^2 + eta^2) and 1/(rho_i + rho_j) (= 1/(2 rhobar)).
    ! XSPH: v_hat_i - v_i = eps sum_j m_j (v_j - v_i) W_ij / rhobar.
    ax = 0.0_dp; az = 0.0_dp; gx = 0.0_dp; gz = 0.0_dp; drho = 0.0_dp; sig = 0.0_dp
    uxs = 0.0_dp; wxs = 0.0_dp
    select case (cfg%viscosity)
    case (VISC_ARTIFICIAL)
      ! Monaghan's artificial viscosity: Pi_ij = -alpha cbar mu_ij / rhobar for approaching
      ! pairs, mu = h v.r/(r^2 + eta^2)
      c_av = -cfg%alpha * h
      !$omp simd private(rx, rz, mj, fk, dvx, dvz, vr, pj2, pgrad, pfac, mu, pij, rsum, dinv, &
      !$omp&             d2, rj2, dall, rhobar) reduction(+: ax, az, gx, gz, drho, uxs, wxs) reduction(max: sig)
      do k = 1, ns
        rx = xi - xs(k)
        rz = zi - zs(k)
        mj = ms(k)
        fk = fs(k)
        dvx = ui - us(k)
        dvz = wi - wsv(k)
        vr = dvx * rx + dvz * rz
        rsum = rhoi + rhos(k)
        d2 = r2s(k) + eta2
        rj2 = rhos(k) * rhos(k)
        dall = 1.0_dp / (rj2 * d2 * rsum)
        dinv = dall * rj2                       ! 1/((r^2 + eta^2)(rho_i + rho_j))
        rhobar = 2.0_dp * dinv * d2             ! 1/rhobar
        mu = vr * rsum * dinv
        sig = max(sig, merge(mu, 0.0_dp, mj > 0.0_dp))
        pj2 = dall * d2 * rsum                  ! 1/rho_j^2
        pgrad = (ps_(k) - pi_) * pj2
        pfac = pi_ * (irhoi2 + pj2)
        ! only approaching pairs (vr < 0) feel it: min(vr, 0) (a merge around a division
        ! would stop the loop from vectorising)
        pij = c_av * (ci + css(k)) * min(vr, 0.0_dp) * dinv
        gx = gx - mj * fk * pgrad * rx
        gz = gz - mj * fk * pgrad * rz
        ax = ax - mj * fk * (pfac + pij) * rx
        az = az - mj * fk * (pfac + pij) * rz
        drho = drho + mj * vr * fk
        uxs = uxs - mj * dvx * ws(k) * rhobar
        wxs = wxs - mj * dvz * ws(k) * rhobar
      end do
    case default
      ! the laminar viscosity of Lo & Shao (2002):
      ! sum_j 4 nu m_j (r.gradW) / ((rho_i + rho_j)(r^2 + eta^2)) v_ij; with SPS (fluid i)
      ! the SPS stress divergence sum_j m_j (tau_i/rho_i^2 + tau_j/rho_j^2) . grad W (the
      ! stored tau being tau/rho) and the velocity gradient for the next stress update.
      c_lam = 4.0_dp * cfg%nu
      !$omp simd private(rx, rz, mj, fk, dvx, dvz, vr, pj2, pgrad, pfac, lam, mu, rsum, dinv, &
      !$omp&             d2, rj2, dall) reduction(+: ax, az, gx, gz, drho) reduction(max: sig)
      do k = 1, ns
        rx = xi - xs(k)
        rz = zi - zs(k)
        mj = ms(k)
        fk = fs(k)
        dvx = ui - us(k)
        dvz = wi - wsv(k)
        vr = dvx * rx + dvz * rz
        rsum = rhoi + rhos(k)
        d2 = r2s(k) + eta2
        rj2 = rhos(k) * rhos(k)
        dall = 1.0_dp / (rj2 * d2 * rsum)
        dinv = dall * rj2
        mu = vr * rsum * dinv
        sig = max(sig, merge(mu, 0.0_dp, mj > 0.0_dp))
        pj2 = dall * d2 * rsum
        pgrad = (ps_(k) - pi_) * pj2
        pfac = pi_ * (irhoi2 + pj2)
        lam = c_lam * mj * r2s(k) * fk * dinv
        gx = gx - mj * fk * pgrad * rx
        gz = gz - mj * fk * pgrad * rz
        ax = ax - mj * fk * pfac * rx + lam * dvx
        az = az - mj * fk * pfac * rz + lam * dvz
        drho = drho + mj * vr * fk
        vols(k) = mj * rhos(k) * pj2             ! m_j / rho_j
      end do
      ! the SPS stress divergence and the velocity gradient in a loop of their own: with
      ! the sums above they would not fit in the 16 vector registers of AVX2
      if (sps) then
        dudx = 0.0_dp; dudz = 0.0_dp; dwdx = 0.0_dp; dwdz = 0.0_dp
        txi = rec_sps(1, i); txzi = rec_sps(2, i); tzi = rec_sps(3, i)
        !$omp simd private(dvx, dvz, fxk, fzk, volj) &
        !$omp&     reduction(+: ax, az, dudx, dudz, dwdx, dwdz)
        do k = 1, ns
          fxk = fs(k) * (xi - xs(k))
          fzk = fs(k) * (zi - zs(k))
          ax = ax + ms(k) * ((txi + txs(k)) * fxk + (txzi + txzs(k)) * fzk)
          az = az + ms(k) * ((txzi + txzs(k)) * fxk + (tzi + tzs(k)) * fzk)
          ! velocity gradient: sum_j V_j (v_j - v_i) (x) grad W, v_j - v_i = -dv
          dvx = ui - us(k)
          dvz = wi - wsv(k)
          volj = vols(k)
          dudx = dudx - volj * dvx * fxk
          dudz = dudz - volj * dvx * fzk
          dwdx = dwdx - volj * dvz * fxk
          dwdz = dwdz - volj * dvz * fzk
        end do
        ps%sxx(i) = dudx
        ps%szz(i) = dwdz
        ps%sxz(i) = 0.5_dp * (dudz + dwdx)
      end if
      ! XSPH in a loop of its own: in the loops above its two sums would push the SPS loop's
      ! variables out of the 16 vector registers
      if (cfg%eps_xsph > 0.0_dp .and. fluid_i) then
        !$omp simd reduction(+: uxs, wxs)
        do k = 1, ns
          uxs = uxs - ms(k) * (ui - us(k)) * ws(k) * 2.0_dp / (rhoi + rhos(k))
          wxs = wxs - ms(k) * (wi - wsv(k)) * ws(k) * 2.0_dp / (rhoi + rhos(k))
        end do
      end if
    end select
    ! the pressure-gradient part, (corrected) L grad W summed: L sum(...) (L is i's own)
    ax = ax + (l11 * gx + l12 * gz)
    az = az + (l21 * gx + l22 * gz)
    if (cfg%eps_xsph > 0.0_dp .and. fluid_i) then
      uxs = cfg%eps_xsph * uxs
      wxs = cfg%eps_xsph * wxs
    else
      uxs = 0.0_dp
      wxs = 0.0_dp
    end if

    ! ---- extrapolated walls: the density the fluid around wall particle i implies, from
    !      the generalised wall condition of Adami, Hu & Adams (2012)
    !        p_w = [sum_f p_f W_wf + (g - a_w) . sum_f rho_f (x_w - x_f) W_wf] / sum_f W_wf
    !      (the fluid's pressure, Shepard-averaged, carried to the wall particle by the
    !      hydrostatic and, for a moving wall, inertial gradient).  The wall's continuity rate
    !      is kept, so that fluid driven at the wall meets the stiff response of a dynamic
    !      boundary, and the density is relaxed towards that of p_w over wall_relaxation
    !      seconds: drho_w/dt = sum_f m_f v_wf . grad W_wf + (rho(p_w) - rho_w) / tau.  A
    !      dynamic wall's density drifts up under waves (its level creeps, lifting the
    !      fluid); the relaxation holds it at the fluid's pressure.  With dbc_clamp (free
    !      surface flows) p_w >= 0 and p_w >= -p_f of every fluid particle in its support,
    !      so the pair term p_f/rho_f^2 + p_w/rho_w^2 never draws fluid in tension (next to a
    !      decelerating paddle, at the free surface) into the wall.
    if (.not. fluid_i .and. cfg%boundary == BC_EXTRAPOLATED) then
      sw = 0.0_dp; spw = 0.0_dp; srw = 0.0_dp; pten = 0.0_dp
      gax = -ps%ax(i)                             ! (g - a_w), g = (0, -g)
      gaz = -cfg%g - ps%az(i)
      do k = 1, ns
        wk = merge(ws(k), 0.0_dp, ms(k) > 0.0_dp)
        sw = sw + wk
        spw = spw + ps_(k) * wk
        srw = srw + rhos(k) * wk * (gax * (xi - xs(k)) + gaz * (zi - zs(k)))
        if (wk > 0.0_dp) pten = max(pten, -ps_(k))
      end do
      pw = 0.0_dp
      if (sw > 0.0_dp) pw = (spw + srw) / sw
      if (cfg%dbc_clamp) then
        pw = max(pw, 0.0_dp, pten)
      else
        pw = max(pw, -0.5_dp * cfg%b)
      end if
      drho = drho + (tait_density(pw, cfg%rho_ref, cfg%b, cfg%gamma) - rhoi) / cfg%wall_relaxation
    end if

    ! ---- density diffusion (delta-SPH, Molteni & Colagrossi 2009), fluid pairs only:
    !      D_i = 2 delta h c0 sum_j (rho_i - rho_j) F_ij r^2/(r^2 + eta^2) V_j
    if (cfg%diffusion == DIFFUSION_MOLTENI .and. fluid_i) then
      c_diff = 2.0_dp * cfg%delta * h * cfg%c0
      !$omp simd private(j) reduction(+: drho)
      do k = 1, ns
        j = nl(nl0 + k)
        drho = drho + c_diff * (rhoi - rhos(k)) * fs(k) * r2s(k) / (r2s(k) + eta2) &
                      * (ms(k) * merge(1.0_dp, 0.0_dp, ps%kind(j) == FLUID)) / rhos(k)
      end do
    end if

    ! ---- repulsive walls: force on fluid i from wall particles, or (for a wall particle i)
    !      the reaction of the fluid particles it repels
    if (nw > 0) then
      call kernel_tables(cfg%kernel, h, nw, r2w, fw, wwall)
      if (fluid_i) then
        do k = 1, nw
          j = jw(k)
          call repulsive_acceleration(rxw(k), rzw(k), ui, wi, ci, zi, ps%u(j), ps%w(j), &
                                      ps%nx(j), ps%nz(j), ps%z(j), ps%spacing(j), fxk, fzk)
          ax = ax + fxk
          az = az + fzk
          call wall_viscosity_acceleration(mi / rhoi, r2w(k) * fw(k), r2w(k), eta2, &
                                           ui - ps%u(j), wi - ps%w(j), fxk, fzk)
          ax = ax + fxk
          az = az + fzk
          sig = max(sig, ((ui - ps%u(j)) * rxw(k) + (wi - ps%w(j)) * rzw(k)) / (r2w(k) + eta2))
        end do
      else
        ! i is a wall particle: reaction = - sum_j m_j f_(j <- i)
        do k = 1, nw
          j = jw(k)
          call repulsive_acceleration(-rxw(k), -rzw(k), ps%u(j), ps%w(j), ps%cs(j), ps%z(j), &
                                      ui, wi, ps%nx(i), ps%nz(i), zi, ps%spacing(i), fxk, fzk)
          ax = ax - ps%mass(j) * fxk
          az = az - ps%mass(j) * fzk
          call wall_viscosity_acceleration(ps%mass(j) / ps%rho(j), r2w(k) * fw(k), r2w(k), eta2, &
                                           ps%u(j) - ui, ps%w(j) - wi, fxk, fzk)
          ax = ax - ps%mass(j) * fxk
          az = az - ps%mass(j) * fzk
        end do
      end if
    end if

    sigma = max(sigma, sig)
    if (fluid_i) then
      az = az - cfg%g
      ps%ax(i) = ax
      ps%az(i) = az
      ps%drho(i) = drho
      ps%ux(i) = ui + uxs
      ps%wx(i) = wi + wxs
      ps%fx(i) = 0.0_dp
      ps%fz(i) = 0.0_dp
      a2 = ax * ax + az * az
      amax2 = max(amax2, a2)
      cmax = max(cmax, ci)
    else
      ! boundary particle: its motion is prescribed; keep the force the fluid exerts on it
      if (repulsive) then
        ps%fx(i) = ax
        ps%fz(i) = az
        ps%drho(i) = 0.0_dp
      else
        ps%fx(i) = mi * ax
        ps%fz(i) = mi * az
        ps%drho(i) = drho
      end if
      ! ax, az of a boundary particle hold its prescribed acceleration (move_groups)
      if (ki == FIXED_BOUNDARY) then
        ps%ax(i) = 0.0_dp
        ps%az(i) = 0.0_dp
      end if
      ps%ux(i) = ui
      ps%wx(i) = wi
    end if
  end subroutine particle_rates

  !> particle_rates with the pair terms in single precision (physics.precision = "mixed";
  !> artificial viscosity, dynamic boundaries, no density diffusion): the same formulas as the
  !> artificial-viscosity loop of particle_rates, with 8-wide instead of 4-wide vectors and
  !> 32-byte partner records.  Distances are differences of positions within the domain;
  !> the sums over the partners are single precision (about 50 terms each), the results are
  !> stored in the double-precision state, where the time integration stays.
  subroutine particle_rates_mixed(i, amax2, cmax, sigma, worst)
    integer, intent(in) :: i
    real(dp), intent(inout) :: amax2, cmax, sigma
    integer, intent(inout) :: worst
    real(sp) :: r2s(LB), fs(LB), ws(LB), rxs(LB), rzs(LB), us(LB), wsv(LB), rhos(LB), ps_(LB)
    real(sp) :: ms(LB), css(LB)
    integer :: ns, nl0, ntot, k, ki
    real(sp) :: xi, zi, ui, wi, rhoi, pi_, ci, h, eta2, four_h2, irhoi2, r2
    real(sp) :: rx, rz, dvx, dvz, vr, mj, fk, pfac, mu, pij, c_av
    real(sp) :: ax, az, drho, sig, uxs, wxs, rhobar, pj2, rsum, dinv, d2, rj2, dall
    real(dp) :: axd, azd
    logical :: fluid_i

    ki = ps%kind(i)
    if (ki == INACTIVE) then
      ps%ax(i) = 0.0_dp; ps%az(i) = 0.0_dp; ps%drho(i) = 0.0_dp
      ps%ux(i) = 0.0_dp; ps%wx(i) = 0.0_dp; ps%fx(i) = 0.0_dp; ps%fz(i) = 0.0_dp
      return
    end if
    fluid_i = (ki == FLUID)
    h = real(cfg%h, sp)
    eta2 = 0.01_sp * h * h
    four_h2 = 4.0_sp * h * h
    xi = rec_sp(1, i); zi = rec_sp(2, i)
    ui = rec_sp(3, i); wi = rec_sp(4, i); rhoi = rec_sp(5, i); pi_ = rec_sp(6, i); ci = rec_sp(8, i)
    irhoi2 = 1.0_sp / (rhoi * rhoi)
    nl0 = nl_start(i)
    ntot = nl_start(i + 1) - nl0
    ns = nl_nsph(i)
    if (ntot >= MAX_LIST - 1) worst = max(worst, i)     ! the list was cut: clumping

    call sph_gather_records_sp(ns, nl(nl0 + 1:nl0 + ns), rec_sp, rxs, rzs, us, wsv, rhos, ps_, ms, css)
    !$omp simd private(r2)
    do k = 1, ns
      rxs(k) = xi - rxs(k)
      rzs(k) = zi - rzs(k)
      r2 = rxs(k) * rxs(k) + rzs(k) * rzs(k)
      r2s(k) = r2
      ms(k) = merge(ms(k), 0.0_sp, (r2 < four_h2) .and. (r2 > 0.0_sp))
    end do
    call kernel_tables_sp(cfg%kernel, h, ns, r2s, fs, ws)
    if (ns > MAX_NEIGHBOURS) then
      if (count(ms(1:ns) > 0.0_sp) > MAX_NEIGHBOURS) worst = max(worst, i)
    end if

    ! momentum, continuity, Monaghan's artificial viscosity and XSPH as in particle_rates
    ax = 0.0_sp; az = 0.0_sp; drho = 0.0_sp; sig = 0.0_sp; uxs = 0.0_sp; wxs = 0.0_sp
    c_av = real(-cfg%alpha * cfg%h, sp)
    !$omp simd private(rx, rz, mj, fk, dvx, dvz, vr, pj2, pfac, mu, pij, rsum, dinv, &
    !$omp&             d2, rj2, dall, rhobar) reduction(+: ax, az, drho, uxs, wxs) reduction(max: sig)
    do k = 1, ns
      rx = rxs(k)
      rz = rzs(k)
      mj = ms(k)
      fk = fs(k)
      dvx = ui - us(k)
      dvz = wi - wsv(k)
      vr = dvx * rx + dvz * rz
      rsum = rhoi + rhos(k)
      d2 = r2s(k) + eta2
      rj2 = rhos(k) * rhos(k)
      dall = 1.0_sp / (rj2 * d2 * rsum)
      dinv = dall * rj2                       ! 1/((r^2 + eta^2)(rho_i + rho_j))
      rhobar = 2.0_sp * dinv * d2             ! 1/rhobar
      mu = vr * rsum * dinv
      sig = max(sig, merge(mu, 0.0_sp, mj > 0.0_sp))
      pj2 = dall * d2 * rsum                  ! 1/rho_j^2
      pfac = pi_ * irhoi2 + ps_(k) * pj2
      pij = c_av * (ci + css(k)) * min(vr, 0.0_sp) * dinv
      ax = ax - mj * fk * (pfac + pij) * rx
      az = az - mj * fk * (pfac + pij) * rz
      drho = drho + mj * vr * fk
      uxs = uxs - mj * dvx * ws(k) * rhobar
      wxs = wxs - mj * dvz * ws(k) * rhobar
    end do

    sigma = max(sigma, real(sig, dp))
    axd = real(ax, dp)
    azd = real(az, dp)
    ps%drho(i) = real(drho, dp)
    if (fluid_i) then
      azd = azd - cfg%g
      ps%ax(i) = axd
      ps%az(i) = azd
      ps%ux(i) = ps%u(i) + cfg%eps_xsph * real(uxs, dp)
      ps%wx(i) = ps%w(i) + cfg%eps_xsph * real(wxs, dp)
      ps%fx(i) = 0.0_dp
      ps%fz(i) = 0.0_dp
      amax2 = max(amax2, axd * axd + azd * azd)
      cmax = max(cmax, ps%cs(i))
    else
      ! dynamic boundary particle: its motion is prescribed; keep the force the fluid exerts
      ps%fx(i) = ps%mass(i) * axd
      ps%fz(i) = ps%mass(i) * azd
      if (ki == FIXED_BOUNDARY) then
        ps%ax(i) = 0.0_dp
        ps%az(i) = 0.0_dp
      end if
      ps%ux(i) = ps%u(i)
      ps%wx(i) = ps%w(i)
    end if
  end subroutine particle_rates_mixed

end module sph_forces
