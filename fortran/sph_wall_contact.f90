!> Walls that fluid cannot cross (physics.wall_contact): the kinematic condition u . n = u_w . n
!> at a wall of particle layers, kept at the end of every step.
!>
!> Over walls of particle layers (dynamic, extrapolated, mDBC) nothing but the pressure of the
!> wall particles holds the fluid off, and that pressure is the fluid's own (mDBC: extrapolated
!> from the ghost node) with no stiffening as a particle closes in.  At low viscosity a fast
!> sheet of water driven into a corner (a bore running along the berm's crest into the wall,
!> the backwash at the paddle) can carry a particle through the face; once between the wall's
!> layers nothing pushes it out, it sinks through them and is stretched there until the run
!> stops on its density.  Here a fluid particle found behind the face of the wall particle
!> nearest to it is put back on the face, x_i <- x_i - g n_b (g < 0 its signed distance to
!> the face, n_b that particle's wall normal), and the part of its velocity that closes on
!> the wall, (u_i - u_b) . n_b < 0, is taken out: a perfectly inelastic contact in the normal
!> direction, the tangential velocity kept.  The face lies wall_depth in front of each wall
!> particle along its normal (sph_mdbc's ghost construction).  Only a particle that has just
!> crossed (by at most MAX_PUSH particle spacings; a step moves a particle by a few hundredths
!> of one) is put back, and only by the wall particle it is beside (tangential offset at
!> most TANGENT spacings), so that water which went over a wall and lies behind it or on its
!> top is left where it is.  The momentum taken out, m_i (u_i - u_b) . n_b n_b, is the wall's
!> impulse: it is added to the force the wall particle records for the step (fx, fz; sph_gauges
!> sums them per wall), as m_i ((u_i - u_b) . n_b) n_b / dt, so that the wall force keeps the
!> whole momentum the fluid gives up.  Each fluid particle reads wall particles only and
!> writes only itself, and the impulses are added to the walls afterwards in particle order:
!> the result does not depend on the number of threads.
module sph_wall_contact
  use sph_kinds, only: dp
  use sph_state
  use sph_neighbours, only: grid_cell_range, grid_cell_xz
  implicit none
  private
  public :: keep_fluid_out_of_walls

  !> fluid particles put back on a wall's face since the run began (checkpoints carry it)
  integer, public :: n_wall_contacts_total = 0
  real(dp), parameter :: MAX_PUSH = 0.25_dp    !< deepest crossing put back (particle spacings)
  real(dp), parameter :: TANGENT = 0.75_dp     !< widest tangential offset from the wall particle
  !> by fluid particle, in the last pass: the wall particle it hit (0: none) and its closing speed
  integer, allocatable :: wall_hit(:)
  real(dp), allocatable :: hit_speed(:)

contains

  !> Put back the fluid particles that have crossed a wall's face; returns how many.
  subroutine keep_fluid_out_of_walls(dt, n_put_back)
    real(dp), intent(in) :: dt              !< the step just taken (s)
    integer, intent(out) :: n_put_back
    integer :: i, ix, iz, dx, dz, j1, j2, j, nearest
    real(dp) :: s, rx, rz, r2, best, sn, st, gap, vn, reach2

    n_put_back = 0
    if (allocated(wall_hit)) then
      if (size(wall_hit) /= ps%n) deallocate(wall_hit, hit_speed)
    end if
    if (.not. allocated(wall_hit)) allocate(wall_hit(ps%n), hit_speed(ps%n))
    s = cfg%dp_fluid
    reach2 = (1.5_dp * s)**2
    !$omp parallel do schedule(dynamic, 64) reduction(+:n_put_back) &
    !$omp   private(ix, iz, dx, dz, j1, j2, j, nearest, rx, rz, r2, best, sn, st, gap, vn)
    do i = 1, ps%n
      wall_hit(i) = 0
      if (ps%kind(i) /= FLUID) cycle
      ! its cell at the last sort: the 3 x 3 cells around hold everything within 2h of it
      ! (the Verlet-skin argument of sph_neighbours), and the nearest wall particle is closer
      call grid_cell_xz(i, ix, iz)
      nearest = 0
      best = reach2
      do dz = -1, 1
        do dx = -1, 1
          call grid_cell_range(ix + dx, iz + dz, j1, j2)
          do j = j1, j2
            if (ps%kind(j) /= FIXED_BOUNDARY .and. ps%kind(j) /= MOVING_BOUNDARY) cycle
            if (.not. (ps%wall_depth(j) > 0.0_dp)) cycle
            rx = ps%x(i) - ps%x(j)
            rz = ps%z(i) - ps%z(j)
            r2 = rx * rx + rz * rz
            if (r2 < best) then
              best = r2
              nearest = j
            end if
          end do
        end do
      end do
      if (nearest == 0) cycle
      j = nearest
      rx = ps%x(i) - ps%x(j)
      rz = ps%z(i) - ps%z(j)
      sn = rx * ps%nx(j) + rz * ps%nz(j)              ! along the wall normal, from the particle
      st = abs(rx * ps%nz(j) - rz * ps%nx(j))         ! across it
      gap = sn - ps%wall_depth(j)                      ! signed distance to the wall's face
      if (gap >= 0.0_dp .or. gap < -MAX_PUSH * s .or. st > TANGENT * s) cycle
      ps%x(i) = ps%x(i) - gap * ps%nx(j)
      ps%z(i) = ps%z(i) - gap * ps%nz(j)
      vn = (ps%u(i) - ps%u(j)) * ps%nx(j) + (ps%w(i) - ps%w(j)) * ps%nz(j)
      if (vn < 0.0_dp) then
        ps%u(i) = ps%u(i) - vn * ps%nx(j)
        ps%w(i) = ps%w(i) - vn * ps%nz(j)
        wall_hit(i) = j
        hit_speed(i) = vn
      end if
      n_put_back = n_put_back + 1
    end do
    !$omp end parallel do
    if (n_put_back > 0) then
      do i = 1, ps%n
        j = wall_hit(i)
        if (j == 0) cycle
        ps%fx(j) = ps%fx(j) + ps%mass(i) * hit_speed(i) * ps%nx(j) / dt
        ps%fz(j) = ps%fz(j) + ps%mass(i) * hit_speed(i) * ps%nz(j) / dt
      end do
    end if
    n_wall_contacts_total = n_wall_contacts_total + n_put_back
  end subroutine keep_fluid_out_of_walls

end module sph_wall_contact
