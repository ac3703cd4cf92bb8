!> Time integration: predictor-corrector (SPHysics, Monaghan 1989), Verlet (Verlet 1967 with
!> a first-order step every N steps), symplectic position-Verlet (Leimkuhler 1996) and the
!> leapfrog (position Verlet with one rate evaluation per step), with
!> the moving boundaries placed at the stage times given by the caller, the variable time
!> step (Monaghan & Kos 1999), the density filter and the per-step stability checks.
module sph_integrator
  use sph_kinds, only: dp
  use sph_state
  use sph_eos, only: tait_refresh
  use sph_forces, only: compute_rates, dt_force, dt_sound
  use sph_boundaries, only: move_groups
  use sph_filter, only: apply_density_filter
  use sph_neighbours, only: grid_needs_sort, grid_sort
  use sph_wall_contact, only: keep_fluid_out_of_walls
  implicit none
  private
  public :: take_step, refresh_pressure, check_state, rates_now
  public :: last_dt_force, last_dt_sound, n_dropped, verlet_started

  real(dp) :: last_dt_force = 0.0_dp, last_dt_sound = 0.0_dp
  integer :: n_dropped = 0
  logical :: verlet_started = .false.

contains

  !> Pressure and sound speed from density (all particles: an inactive particle's density
  !> is frozen, so its pressure is what it was).
  subroutine refresh_pressure()
    call tait_refresh(ps%n, ps%rho, cfg%rho_ref, cfg%b, cfg%c0, cfg%gamma, ps%p, ps%cs)
  end subroutine refresh_pressure

  !> Re-sort if needed, then evaluate the rates.
  subroutine rates_now(status, message)
    integer, intent(out) :: status
    character(len=*), intent(out) :: message
    if (grid_needs_sort()) call grid_sort()
    call compute_rates(status, message)
  end subroutine rates_now

  !> One time step of length dt (step_number counts from 1).  kin_mid and kin_end are the
  !> rigid kinematics [X, Z, theta, U, W, omega] of each moving group at t + dt/2 and t + dt.
  !> On return dt_next is the time step the CFL conditions allow for the next step.
  subroutine take_step(step_number, dt, ng, kin_mid, kin_end, dt_next, status, message)
    integer, intent(in) :: step_number, ng
    real(dp), intent(in) :: dt
    real(dp), intent(in) :: kin_mid(6, ng), kin_end(6, ng)
    real(dp), intent(out) :: dt_next
    integer, intent(out) :: status
    character(len=*), intent(out) :: message
    real(dp) :: dtf1, dts1
    logical :: wall_density
    integer :: n_back

    dt_next = dt
    ! walls of particle layers (dynamic, extrapolated): density updated only every
    ! dbc_every steps (SPHysics' ndt_DBCPerform); mDBC sets it at each rate evaluation
    ! (and, with mDBC, where a particle's ghost node lies in solid)
    wall_density = (cfg%boundary /= BC_REPULSIVE) .and. (cfg%boundary /= BC_MDBC) .and. &
                   (mod(step_number, max(cfg%dbc_every, 1)) == 0)

    select case (cfg%scheme)
    case (SCHEME_PREDICTOR_CORRECTOR, SCHEME_SYMPLECTIC)
      ! stage 1: rates at t^n
      call rates_now(status, message); if (status /= 0) return
      dtf1 = dt_force; dts1 = dt_sound
      call half_update(0.5_dp * dt, wall_density, save_start=.true.)
      if (ng > 0) call move_groups(ng, kin_mid, 0.5_dp * dt)
      call refresh_pressure()
      ! stage 2: rates at t^(n+1/2)
      call rates_now(status, message); if (status /= 0) return
      if (cfg%scheme == SCHEME_PREDICTOR_CORRECTOR) then
        call corrector_update(dt, wall_density)
      else
        call symplectic_update(dt, wall_density, xsph=.false.)
      end if
      if (ng > 0) call move_groups(ng, kin_end, 0.5_dp * dt)
      call refresh_pressure()
      last_dt_force = min(dtf1, dt_force)
      last_dt_sound = min(dts1, dt_sound)
    case (SCHEME_LEAPFROG)
      ! Position Verlet, drift-kick-drift (Leimkuhler & Reich 2004), with one rate
      ! evaluation per step, at the midpoint:
      !   x* = x^n + dt/2 v^n,  v* = v^n + dt/2 a^(n-1/2),  rho* = rho^n + dt/2 (drho/dt)^(n-1/2),
      !   a^(n+1/2), (drho/dt)^(n+1/2) = rates(x*, v*, rho*),
      !   v^(n+1) = v^n + dt a^(n+1/2),  x^(n+1) = x^n + dt/2 (v^n + v^(n+1)),  rho^(n+1) as in
      !   the symplectic scheme.
      ! For forces of the positions alone this is the symplectic scheme above with its first
      ! evaluation saved; the velocity and the density at the midpoint, which the viscous terms
      ! and the pressure need, are predicted with the rates of the step before (held in ax,
      ! az, drho, and in checkpoints).  The first step starts from the rates at t = 0.
      if (.not. verlet_started) then
        call rates_now(status, message); if (status /= 0) return
        verlet_started = .true.
      end if
      call drift_predict(0.5_dp * dt, wall_density)
      if (ng > 0) call move_groups(ng, kin_mid, 0.5_dp * dt)
      call refresh_pressure()
      call rates_now(status, message); if (status /= 0) return
      call symplectic_update(dt, wall_density, xsph=.true.)
      if (ng > 0) call move_groups(ng, kin_end, 0.5_dp * dt)
      call refresh_pressure()
      last_dt_force = dt_force
      last_dt_sound = dt_sound
    case (SCHEME_VERLET)
      call rates_now(status, message); if (status /= 0) return
      call verlet_update(dt, mod(step_number, max(cfg%verlet_every, 1)) == 0 .or. .not. verlet_started)
      verlet_started = .true.
      if (ng > 0) call move_groups(ng, kin_end, dt)
      call refresh_pressure()
      last_dt_force = dt_force
      last_dt_sound = dt_sound
    case default
      status = 2; message = 'unknown time-stepping scheme'; return
    end select

    ! the kinematic wall condition on the step's positions (before the checks and the sort)
    if (cfg%wall_contact .and. cfg%boundary /= BC_REPULSIVE) call keep_fluid_out_of_walls(dt, n_back)

    if (cfg%variable_dt) then
      dt_next = min(cfg%cfl * min(last_dt_force, last_dt_sound), cfg%dt_max)
    else
      dt_next = cfg%dt_fixed
    end if

    if (cfg%filter /= FILTER_NONE .and. cfg%filter_every > 0) then
      if (mod(step_number, cfg%filter_every) == 0) then
        if (grid_needs_sort()) call grid_sort()
        call apply_density_filter()
      end if
    end if

    call check_state(status, message)
    ! the grid brought up to date at the step's end, so that the gauges and probes read
    ! between steps find it current instead of sorting (same sorts at the same positions:
    ! the absorbing paddle's gauge did the same check before each step)
    if (status == 0) then
      if (grid_needs_sort()) call grid_sort()
    end if
  end subroutine take_step

  !> phi = phi^n + tau * dphi/dt for fluid (and wall density on wall-density steps); with
  !> save_start, phi^n = phi is first kept in x0, z0, u0, w0, rho0 (all particles), in the
  !> same pass.
  subroutine half_update(tau, wall_density, save_start)
    real(dp), intent(in) :: tau
    logical, intent(in) :: wall_density
    logical, intent(in), optional :: save_start
    integer :: i
    logical :: save
    save = .false.
    if (present(save_start)) save = save_start
    !$omp parallel do schedule(static)
    do i = 1, ps%n
      if (save) then
        ps%x0(i) = ps%x(i); ps%z0(i) = ps%z(i)
        ps%u0(i) = ps%u(i); ps%w0(i) = ps%w(i)
        ps%rho0(i) = ps%rho(i)
      end if
      select case (ps%kind(i))
      case (FLUID)
        ps%x(i) = ps%x0(i) + tau * ps%ux(i)
        ps%z(i) = ps%z0(i) + tau * ps%wx(i)
        ps%u(i) = ps%u0(i) + tau * ps%ax(i)
        ps%w(i) = ps%w0(i) + tau * ps%az(i)
        ps%rho(i) = ps%rho0(i) + tau * ps%drho(i)
      case (FIXED_BOUNDARY, MOVING_BOUNDARY)
        if (wall_density) call wall_density_update(i, tau)
      end select
    end do
    !$omp end parallel do
  end subroutine half_update

  !> The leapfrog's midpoint: x = x^n + tau v^n, v = v^n + tau a, rho = rho^n + tau drho/dt with
  !> the rates of the last evaluation; phi^n kept in x0, z0, u0, w0, rho0 (all particles).
  subroutine drift_predict(tau, wall_density)
    real(dp), intent(in) :: tau
    logical, intent(in) :: wall_density
    integer :: i
    !$omp parallel do schedule(static)
    do i = 1, ps%n
      ps%x0(i) = ps%x(i); ps%z0(i) = ps%z(i)
      ps%u0(i) = ps%u(i); ps%w0(i) = ps%w(i)
      ps%rho0(i) = ps%rho(i)
      select case (ps%kind(i))
      case (FLUID)
        ps%x(i) = ps%x0(i) + tau * ps%u0(i)
        ps%z(i) = ps%z0(i) + tau * ps%w0(i)
        ps%u(i) = ps%u0(i) + tau * ps%ax(i)
        ps%w(i) = ps%w0(i) + tau * ps%az(i)
        ps%rho(i) = ps%rho0(i) + tau * ps%drho(i)
      case (FIXED_BOUNDARY, MOVING_BOUNDARY)
        if (wall_density) call wall_density_update(i, tau)
      end select
    end do
    !$omp end parallel do
  end subroutine drift_predict

  !> Explicit midpoint: phi^(n+1) = phi^n + dt * dphi/dt(t^(n+1/2)).
  subroutine corrector_update(dt, wall_density)
    real(dp), intent(in) :: dt
    logical, intent(in) :: wall_density
    call half_update(dt, wall_density)
  end subroutine corrector_update

  !> Symplectic corrector (SPHysics): v^(n+1) = v^n + dt a*, x^(n+1) = x^n + dt/2 (v^n + v^(n+1)),
  !> rho^(n+1) = rho^n (2 - eps dt)/(2 + eps dt) with eps = -(drho/dt)*/rho*.  With xsph (the
  !> leapfrog's corrector) the midpoint's XSPH correction joins the positions:
  !> x^(n+1) += dt (v_hat - v)^(n+1/2).
  subroutine symplectic_update(dt, wall_density, xsph)
    real(dp), intent(in) :: dt
    logical, intent(in) :: wall_density
    logical, intent(in) :: xsph
    integer :: i
    real(dp) :: eps, dux, dwx
    !$omp parallel do private(eps, dux, dwx) schedule(static)
    do i = 1, ps%n
      select case (ps%kind(i))
      case (FLUID)
        dux = 0.0_dp; dwx = 0.0_dp
        if (xsph) then
          dux = ps%ux(i) - ps%u(i)
          dwx = ps%wx(i) - ps%w(i)
        end if
        eps = -ps%drho(i) / ps%rho(i)
        ps%rho(i) = ps%rho0(i) * (2.0_dp - eps * dt) / (2.0_dp + eps * dt)
        ps%u(i) = ps%u0(i) + dt * ps%ax(i)
        ps%w(i) = ps%w0(i) + dt * ps%az(i)
        ps%x(i) = ps%x0(i) + 0.5_dp * dt * (ps%u0(i) + ps%u(i))
        ps%z(i) = ps%z0(i) + 0.5_dp * dt * (ps%w0(i) + ps%w(i))
        if (xsph) then
          ps%x(i) = ps%x(i) + dt * dux
          ps%z(i) = ps%z(i) + dt * dwx
        end if
      case (FIXED_BOUNDARY, MOVING_BOUNDARY)
        if (wall_density) then
          eps = -ps%drho(i) / ps%rho(i)
          ps%rho(i) = ps%rho0(i) * (2.0_dp - eps * dt) / (2.0_dp + eps * dt)
          if (cfg%dbc_clamp) ps%rho(i) = max(ps%rho(i), cfg%rho_ref)
        end if
      end select
    end do
    !$omp end parallel do
  end subroutine symplectic_update

  !> Verlet (SPHysics): x^(n+1) = x^n + dt v_hat^n + dt^2/2 a^n; v^(n+1) = v^(n-1) + 2 dt a^n,
  !> every N-th step (and the first) v^(n+1) = v^n + dt a^n.  x0/u0/w0/rho0 hold step n-1.
  subroutine verlet_update(dt, first_order)
    real(dp), intent(in) :: dt
    logical, intent(in) :: first_order
    integer :: i
    real(dp) :: un, wn, rn
    !$omp parallel do private(un, wn, rn) schedule(static)
    do i = 1, ps%n
      select case (ps%kind(i))
      case (FLUID)
        un = ps%u(i); wn = ps%w(i); rn = ps%rho(i)
        ps%x(i) = ps%x(i) + dt * ps%ux(i) + 0.5_dp * dt * dt * ps%ax(i)
        ps%z(i) = ps%z(i) + dt * ps%wx(i) + 0.5_dp * dt * dt * ps%az(i)
        if (first_order) then
          ps%u(i) = un + dt * ps%ax(i)
          ps%w(i) = wn + dt * ps%az(i)
          ps%rho(i) = rn + dt * ps%drho(i)
        else
          ps%u(i) = ps%u0(i) + 2.0_dp * dt * ps%ax(i)
          ps%w(i) = ps%w0(i) + 2.0_dp * dt * ps%az(i)
          ps%rho(i) = ps%rho0(i) + 2.0_dp * dt * ps%drho(i)
        end if
        ps%u0(i) = un; ps%w0(i) = wn; ps%rho0(i) = rn
      case (FIXED_BOUNDARY, MOVING_BOUNDARY)
        if (cfg%boundary /= BC_REPULSIVE .and. cfg%boundary /= BC_MDBC) then      ! walls of particle layers
          rn = ps%rho(i)
          if (first_order) then
            ps%rho(i) = rn + dt * ps%drho(i)
          else
            ps%rho(i) = ps%rho0(i) + 2.0_dp * dt * ps%drho(i)
          end if
          ps%rho0(i) = rn
        end if
      end select
    end do
    !$omp end parallel do
  end subroutine verlet_update

  subroutine wall_density_update(i, tau)
    integer, intent(in) :: i
    real(dp), intent(in) :: tau
    ps%rho(i) = ps%rho0(i) + tau * ps%drho(i)
    if (cfg%dbc_clamp) ps%rho(i) = max(ps%rho(i), cfg%rho_ref)
  end subroutine wall_density_update

  !> Stability checks after a step: non-finite values, fluid density outside
  !> [rho_low, rho_high] rho0, particles outside the domain (stopped, or dropped when
  !> escape_policy = 1).  status 3 with a message naming the particle and the cause.
  subroutine check_state(status, message)
    integer, intent(out) :: status
    character(len=*), intent(out) :: message
    integer :: i, bad, dropped
    real(dp) :: r
    status = 0
    message = ''
    bad = 0
    dropped = 0
    !$omp parallel do private(r) reduction(max: bad) reduction(+: dropped) schedule(static)
    do i = 1, ps%n
      if (ps%kind(i) == INACTIVE) cycle
      if (.not. (abs(ps%x(i)) < huge(1.0_dp) .and. abs(ps%z(i)) < huge(1.0_dp) .and. &
                 abs(ps%u(i)) < huge(1.0_dp) .and. abs(ps%w(i)) < huge(1.0_dp) .and. &
                 abs(ps%rho(i)) < huge(1.0_dp))) then
        bad = max(bad, i)
        cycle
      end if
      if (ps%kind(i) /= FLUID) cycle
      r = ps%rho(i) / cfg%rho_ref
      if (r < cfg%rho_low .or. r > cfg%rho_high) then
        bad = max(bad, i)
        cycle
      end if
      if (ps%x(i) < cfg%xmin .or. ps%x(i) > cfg%xmax .or. ps%z(i) < cfg%zmin .or. &
          ps%z(i) > cfg%zmax) then
        if (cfg%escape_policy == 1) then
          ps%kind(i) = INACTIVE
          ps%u(i) = 0.0_dp; ps%w(i) = 0.0_dp
          dropped = dropped + 1
        else
          bad = max(bad, i)
        end if
      end if
    end do
    !$omp end parallel do
    n_dropped = n_dropped + dropped
    if (bad == 0) return
    i = bad
    status = 3
    if (.not. (abs(ps%x(i)) < huge(1.0_dp) .and. abs(ps%z(i)) < huge(1.0_dp) .and. &
               abs(ps%u(i)) < huge(1.0_dp) .and. abs(ps%w(i)) < huge(1.0_dp) .and. &
               abs(ps%rho(i)) < huge(1.0_dp))) then
      write (message, '(a,i0,a)') 'particle ', ps%id(i), ': position, velocity or density is not finite (NaN/Inf)'
    else if (ps%rho(i) / cfg%rho_ref < cfg%rho_low .or. ps%rho(i) / cfg%rho_ref > cfg%rho_high) then
      write (message, '(a,i0,a,f7.4,a,f5.3,a,f5.3,a,f8.4,a,f8.4,a)') 'particle ', ps%id(i), &
        ': density ', ps%rho(i) / cfg%rho_ref, ' rho0 outside [', cfg%rho_low, ', ', cfg%rho_high, &
        '] at x = ', ps%x(i), ' m, z = ', ps%z(i), ' m'
    else
      write (message, '(a,i0,a,es10.3,a,es10.3,a)') 'particle ', ps%id(i), ' left the domain at (', &
        ps%x(i), ', ', ps%z(i), ')'
    end if
  end subroutine check_state

end module sph_integrator
