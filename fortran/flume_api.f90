!> The thin API that Python calls (wrapped by f90wrap): a few coarse calls that work on the
!> whole particle set.  Every routine returns an integer status (0 = success) and never
!> stops the process; the message of the last failure is read with api_last_error.
!>   status 1: bad configuration   2: bad argument   3: the run went unstable
module flume_api
  use sph_kinds, only: dp, msg_len
  use sph_state
  use sph_particles, only: particles_allocate, particles_bytes, N_FIELDS, field_name
  use sph_kernels, only: kernel_is_valid, kernel_values, kernel_gradient_factors
  use sph_neighbours, only: grid_setup, grid_sort, grid_cell_range, grid_cell_xz, n_sorts, grid_needs_sort, &
                            grid_memory, grid_saved_state, grid_restore
  use sph_forces, only: compute_rates, forces_setup, forces_memory, rate_amax, rate_cmax, rate_sigma, dt_force, dt_sound
  use sph_integrator, only: take_step, refresh_pressure, check_state, rates_now, &
                            last_dt_force, last_dt_sound, n_dropped, verlet_started
  use sph_filter, only: apply_density_filter, filter_setup, filter_memory
  use sph_wall_contact, only: n_wall_contacts_total
  use sph_gauges, only: free_surface_level, group_forces, point_pressure, overtopping_flux, fluid_volume_beyond
  !$ use omp_lib
  implicit none
  private
  public :: api_allocate, api_initialise, api_step, api_rates, api_filter
  public :: api_free_surface, api_group_forces, api_point_pressure
  public :: api_overtopping_flux, api_volume_beyond
  public :: api_neighbour_counts, api_neighbour_list, api_kernel
  public :: api_set_threads, api_threads, api_last_error, api_statistics, api_sort
  public :: api_set_zone, api_set_pivot, api_check, api_memory, api_field_count, api_field_name
  public :: api_grid_state, api_grid_restore, api_counters, api_set_counters
  public :: api_wall_contacts, api_set_wall_contacts

  character(len=msg_len), save :: last_error = ''

contains

  subroutine fail(status, code, text)
    integer, intent(out) :: status
    integer, intent(in) :: code
    character(len=*), intent(in) :: text
    status = code
    last_error = text
  end subroutine fail

  !> Message of the last non-zero status.
  subroutine api_last_error(message)
    character(len=msg_len), intent(out) :: message
    message = last_error
  end subroutine api_last_error

  !> Allocate the particle arrays for n particles (previous contents are discarded).
  subroutine api_allocate(n, status)
    integer, intent(in) :: n
    integer, intent(out) :: status
    status = 0
    if (n < 1) then
      call fail(status, 2, 'the particle count must be positive'); return
    end if
    call particles_allocate(n)
    n_dropped = 0
    n_wall_contacts_total = 0
    verlet_started = .false.
  end subroutine api_allocate

  !> The number of particle fields (fortran/sph_fields.fypp) and the name of field k.
  subroutine api_field_count(n)
    integer, intent(out) :: n
    n = N_FIELDS
  end subroutine api_field_count

  subroutine api_field_name(k, name)
    integer, intent(in) :: k
    character(len=16), intent(out) :: name
    name = field_name(k)
  end subroutine api_field_name

  !> Filter zone k (1-based) = [xmin, xmax] x [zmin, zmax]; n_filter_zones is set to k.
  subroutine api_set_zone(k, xmin, xmax, zmin, zmax, status)
    integer, intent(in) :: k
    real(dp), intent(in) :: xmin, xmax, zmin, zmax
    integer, intent(out) :: status
    status = 0
    if (k < 1 .or. k > MAX_ZONES) then
      call fail(status, 2, 'too many density filter zones'); return
    end if
    cfg%filter_zones(:, k) = [xmin, xmax, zmin, zmax]
    cfg%n_filter_zones = k
  end subroutine api_set_zone

  !> Pivot of the rigid motion of moving group g (1-based); n_groups is raised to g.
  subroutine api_set_pivot(g, px, pz, status)
    integer, intent(in) :: g
    real(dp), intent(in) :: px, pz
    integer, intent(out) :: status
    status = 0
    if (g < 1 .or. g > MAX_GROUPS) then
      call fail(status, 2, 'too many boundary groups'); return
    end if
    cfg%pivot_x(g) = px
    cfg%pivot_z(g) = pz
    cfg%n_groups = max(cfg%n_groups, g)
  end subroutine api_set_pivot

  !> Check the configuration, build the neighbour grid, sort the particles and set p, c.
  subroutine api_initialise(status)
    integer, intent(out) :: status
    character(len=msg_len) :: message
    status = 0
    if (ps%n < 1) then
      call fail(status, 1, 'no particles allocated'); return
    end if
    if (.not. kernel_is_valid(cfg%kernel)) then
      call fail(status, 1, 'unknown kernel'); return
    end if
    if (cfg%viscosity < VISC_ARTIFICIAL .or. cfg%viscosity > VISC_LAMINAR_SPS) then
      call fail(status, 1, 'unknown viscosity treatment'); return
    end if
    if (cfg%boundary < BC_REPULSIVE .or. cfg%boundary > BC_MDBC) then
      call fail(status, 1, 'unknown boundary condition'); return
    end if
    if (cfg%wall_slip < SLIP_FREE .or. cfg%wall_slip > SLIP_WALL) then
      call fail(status, 1, 'unknown wall slip condition'); return
    end if
    if (cfg%wall_pressure < WALLP_GRADIENT .or. cfg%wall_pressure > WALLP_HYDROSTATIC) then
      call fail(status, 1, 'unknown mdbc wall pressure'); return
    end if
    if (cfg%scheme < SCHEME_PREDICTOR_CORRECTOR .or. cfg%scheme > SCHEME_LEAPFROG) then
      call fail(status, 1, 'unknown time-stepping scheme'); return
    end if
    if (cfg%filter < FILTER_NONE .or. cfg%filter > FILTER_MLS) then
      call fail(status, 1, 'unknown density filter'); return
    end if
    if (cfg%h <= 0.0_dp .or. cfg%dp_fluid <= 0.0_dp) then
      call fail(status, 1, 'smoothing length and particle spacing must be positive'); return
    end if
    if (cfg%c0 <= 0.0_dp .or. cfg%b <= 0.0_dp) then
      call fail(status, 1, 'speed of sound and Tait B must be positive'); return
    end if
    if (cfg%boundary == BC_EXTRAPOLATED .and. cfg%wall_relaxation <= 0.0_dp) then
      call fail(status, 1, 'the extrapolated boundary needs a positive wall relaxation time'); return
    end if
    if (cfg%boundary == BC_REPULSIVE .and. cfg%h_swl <= 0.0_dp) then
      call fail(status, 1, 'the repulsive boundary needs a positive still water depth'); return
    end if
    if (.not. (cfg%xmax > cfg%xmin .and. cfg%zmax > cfg%zmin)) then
      call fail(status, 1, 'empty domain'); return
    end if
    if (cfg%sps_delta <= 0.0_dp) cfg%sps_delta = cfg%dp_fluid / sqrt(2.0_dp)
    call grid_setup(status, message)
    if (status /= 0) then
      last_error = message; return
    end if
    call forces_setup(ps%n)
    call filter_setup(ps%n)
    call grid_sort()
    call refresh_pressure()
    ps%x0 = ps%x; ps%z0 = ps%z; ps%u0 = ps%u; ps%w0 = ps%w; ps%rho0 = ps%rho
    ps%ux = ps%u; ps%wx = ps%w
    verlet_started = .false.
  end subroutine api_initialise

  !> Advance one step; see sph_integrator%take_step.
  subroutine api_step(step_number, dt, ng, kin_mid, kin_end, dt_next, status)
    integer, intent(in) :: step_number, ng
    real(dp), intent(in) :: dt
    real(dp), intent(in) :: kin_mid(6, ng), kin_end(6, ng)
    real(dp), intent(out) :: dt_next
    integer, intent(out) :: status
    character(len=msg_len) :: message
    dt_next = dt
    if (.not. (dt > 0.0_dp)) then
      call fail(status, 2, 'the time step must be positive'); return
    end if
    call take_step(step_number, dt, ng, kin_mid, kin_end, dt_next, status, message)
    if (status /= 0) last_error = message
  end subroutine api_step

  !> Evaluate the rates at the current state (tests, diagnostics, initial time step).
  subroutine api_rates(status)
    integer, intent(out) :: status
    character(len=msg_len) :: message
    call rates_now(status, message)
    if (status /= 0) last_error = message
  end subroutine api_rates

  !> Stability check of the current state.
  subroutine api_check(status)
    integer, intent(out) :: status
    character(len=msg_len) :: message
    call check_state(status, message)
    if (status /= 0) last_error = message
  end subroutine api_check

  !> Re-sort the particles into cell order now.
  subroutine api_sort()
    call grid_sort()
  end subroutine api_sort

  !> Apply the density filter now.
  subroutine api_filter()
    if (grid_needs_sort()) call grid_sort()
    call apply_density_filter()
    call refresh_pressure()
  end subroutine api_filter

  !> Free-surface level (absolute z) at ng positions; -1e30 where no water is found.
  subroutine api_free_surface(ng, xg, zs)
    integer, intent(in) :: ng
    real(dp), intent(in) :: xg(ng)
    real(dp), intent(out) :: zs(ng)
    if (grid_needs_sort()) call grid_sort()
    call free_surface_level(ng, xg, zs)
  end subroutine api_free_surface

  !> Force per unit width on boundary groups 1..ng from the last rate evaluation.
  subroutine api_group_forces(ng, fx, fz)
    integer, intent(in) :: ng
    real(dp), intent(out) :: fx(ng), fz(ng)
    call group_forces(ng, fx, fz)
  end subroutine api_group_forces

  !> Pressure interpolated at np points.
  subroutine api_point_pressure(np, xp, zp, pout)
    integer, intent(in) :: np
    real(dp), intent(in) :: xp(np), zp(np)
    real(dp), intent(out) :: pout(np)
    if (grid_needs_sort()) call grid_sort()
    call point_pressure(np, xp, zp, pout)
  end subroutine api_point_pressure

  !> Overtopping discharge (m^2/s) across vertical lines x = xc above z = zc (sph_gauges).
  subroutine api_overtopping_flux(ng, xc, zc, q)
    integer, intent(in) :: ng
    real(dp), intent(in) :: xc(ng), zc(ng)
    real(dp), intent(out) :: q(ng)
    if (grid_needs_sort()) call grid_sort()
    call overtopping_flux(ng, xc, zc, q)
  end subroutine api_overtopping_flux

  !> Fluid volume per unit width beyond x = xc (particle bookkeeping).
  subroutine api_volume_beyond(ng, xc, vol)
    integer, intent(in) :: ng
    real(dp), intent(in) :: xc(ng)
    real(dp), intent(out) :: vol(ng)
    call fluid_volume_beyond(ng, xc, vol)
  end subroutine api_volume_beyond

  !> Number of neighbours (any kind, r < 2h) of every particle, by the cell search.
  subroutine api_neighbour_counts(n, counts)
    integer, intent(in) :: n
    integer, intent(out) :: counts(n)
    integer :: i, dx, dz, ix, iz, j1, j2, j
    real(dp) :: four_h2
    four_h2 = 4.0_dp * cfg%h**2
    if (grid_needs_sort()) call grid_sort()
    counts = 0
    do i = 1, min(n, ps%n)
      if (ps%kind(i) == INACTIVE) cycle
      call grid_cell_xz(i, ix, iz)
      do dz = -1, 1
        do dx = -1, 1
          call grid_cell_range(ix + dx, iz + dz, j1, j2)
          do j = j1, j2
            if (j == i .or. ps%kind(j) == INACTIVE) cycle
            if ((ps%x(i) - ps%x(j))**2 + (ps%z(i) - ps%z(j))**2 < four_h2) counts(i) = counts(i) + 1
          end do
        end do
      end do
    end do
  end subroutine api_neighbour_counts

  !> Original ids of the neighbours of particle i (1-based current index).
  subroutine api_neighbour_list(i, maxn, ids, nfound)
    integer, intent(in) :: i, maxn
    integer, intent(out) :: ids(maxn)
    integer, intent(out) :: nfound
    integer :: dx, dz, ix, iz, j1, j2, j
    real(dp) :: four_h2
    four_h2 = 4.0_dp * cfg%h**2
    ids = -1
    nfound = 0
    if (i < 1 .or. i > ps%n) return
    if (ps%kind(i) == INACTIVE) return
    call grid_cell_xz(i, ix, iz)
    do dz = -1, 1
      do dx = -1, 1
        call grid_cell_range(ix + dx, iz + dz, j1, j2)
        do j = j1, j2
          if (j == i .or. ps%kind(j) == INACTIVE) cycle
          if ((ps%x(i) - ps%x(j))**2 + (ps%z(i) - ps%z(j))**2 < four_h2) then
            nfound = nfound + 1
            if (nfound <= maxn) ids(nfound) = ps%id(j)
          end if
        end do
      end do
    end do
  end subroutine api_neighbour_list

  !> Kernel values and gradient factors at n distances (unit tests).
  subroutine api_kernel(kernel, h, n, r, w, f)
    integer, intent(in) :: kernel, n
    real(dp), intent(in) :: h
    real(dp), intent(in) :: r(n)
    real(dp), intent(out) :: w(n), f(n)
    call kernel_values(kernel, h, n, r, w)
    call kernel_gradient_factors(kernel, h, n, r, f)
  end subroutine api_kernel

  !> Bytes allocated by the Fortran core: particle arrays, grid and neighbour lists, and
  !> the work arrays of the pair loop and the filter (per-thread stack buffers not counted).
  subroutine api_memory(bytes)
    real(dp), intent(out) :: bytes
    bytes = 0.0_dp
    if (allocated(ps%x)) bytes = particles_bytes()
    bytes = bytes + grid_memory() + forces_memory() + filter_memory()
  end subroutine api_memory

  !> Use n OpenMP threads (no effect without OpenMP).
  subroutine api_set_threads(n)
    integer, intent(in) :: n
    !$ if (n > 0) call omp_set_num_threads(n)
  end subroutine api_set_threads

  !> Number of threads the parallel loops use (1 without OpenMP).
  subroutine api_threads(n)
    integer, intent(out) :: n
    n = 1
    !$ n = omp_get_max_threads()
  end subroutine api_threads

  !> Statistics of the last step: dt limits, max acceleration, max sound speed, number of
  !> re-sorts and of dropped particles.
  subroutine api_statistics(dtf, dts, amax, cmax, sigma, sorts, dropped)
    real(dp), intent(out) :: dtf, dts, amax, cmax, sigma
    integer, intent(out) :: sorts, dropped
    dtf = last_dt_force
    dts = last_dt_sound
    if (.not. (dtf > 0.0_dp)) dtf = dt_force
    if (.not. (dts > 0.0_dp)) dts = dt_sound
    amax = rate_amax
    cmax = rate_cmax
    sigma = rate_sigma
    sorts = n_sorts
    dropped = n_dropped
  end subroutine api_statistics

  !> Positions and kinds at the last neighbour sort (checkpoints).
  subroutine api_grid_state(n, xo, zo, ko, status)
    integer, intent(in) :: n
    real(dp), intent(out) :: xo(n), zo(n)
    integer, intent(out) :: ko(n)
    integer, intent(out) :: status
    status = 0
    xo = 0.0_dp; zo = 0.0_dp; ko = 0
    if (n /= ps%n) then
      call fail(status, 2, 'array size differs from the particle count'); return
    end if
    call grid_saved_state(n, xo, zo, ko)
  end subroutine api_grid_state

  !> Rebuild the neighbour grid of a checkpoint (see sph_neighbours%grid_restore).
  subroutine api_grid_restore(n, xo, zo, ko, sorts, status)
    integer, intent(in) :: n, sorts
    real(dp), intent(in) :: xo(n), zo(n)
    integer, intent(in) :: ko(n)
    integer, intent(out) :: status
    status = 0
    if (n /= ps%n) then
      call fail(status, 2, 'array size differs from the particle count'); return
    end if
    call grid_restore(n, xo, zo, ko, sorts)
  end subroutine api_grid_restore

  !> The integrator's counters (checkpoints): dropped particles, whether the Verlet scheme
  !> has started (1/0), and the dt limits of the last step.
  subroutine api_counters(dropped, started, dtf, dts)
    integer, intent(out) :: dropped, started
    real(dp), intent(out) :: dtf, dts
    dropped = n_dropped
    started = merge(1, 0, verlet_started)
    dtf = last_dt_force
    dts = last_dt_sound
  end subroutine api_counters

  !> Fluid particles put back on a wall's face since the run began (physics.wall_contact).
  subroutine api_wall_contacts(count)
    integer, intent(out) :: count
    count = n_wall_contacts_total
  end subroutine api_wall_contacts

  subroutine api_set_wall_contacts(count)
    integer, intent(in) :: count
    n_wall_contacts_total = count
  end subroutine api_set_wall_contacts

  subroutine api_set_counters(dropped, started, dtf, dts)
    integer, intent(in) :: dropped, started
    real(dp), intent(in) :: dtf, dts
    n_dropped = dropped
    verlet_started = (started /= 0)
    last_dt_force = dtf
    last_dt_sound = dts
  end subroutine api_set_counters

end module flume_api
