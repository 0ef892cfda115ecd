-- A solar system built from Lua classes: a Planet class inherits from relief.Model and spins its
-- own body; a Moon class inherits from Planet and also counts its orbits. Each orbit is an empty
-- entity the body hangs from, so rotating an orbit carries everything below it.

local Planet = relief.class(relief.Model, "Planet")

-- args: the constructor table; fields other than the engine's (mesh, position, …) reach init.
function Planet:init(args)
  self.spin = args.spin or 1.0        -- radians per second about the body's own axis
  self.angle = 0.0
end

function Planet:update(dt)
  self.angle = self.angle + self.spin * dt
  self.rotation = quat.from_axis_angle(vec3(0, 1, 0), self.angle)
  relief.Model.update(self, dt)
end

local Moon = relief.class(Planet, "Moon")

function Moon:init(args)
  Moon.super.init(self, args)
  self.orbits = 0
end

function Moon:update(dt)
  Moon.super.update(self, dt)
  local parent_orbit = self:parent()
  if parent_orbit.turned and parent_orbit.turned >= 2 * math.pi * (self.orbits + 1) then
    self.orbits = self.orbits + 1
  end
end

-- An orbit: an empty entity turning at `speed` radians per second.
local Orbit = relief.class(relief.Entity, "Orbit")
function Orbit:init(args)
  self.speed = args.speed
  self.turned = 0.0
end
function Orbit:update(dt)
  self.turned = self.turned + self.speed * dt
  self.rotation = quat.from_axis_angle(vec3(0, 1, 0), self.turned)
end

local rock = relief.material{
  diffuse_texture = relief.texture.brick_diffuse(),
  normal_texture = relief.texture.brick_normal(),
  shininess = 12,
}
local glow = relief.material{ diffuse = rgb(1, 0.8, 0.3), emissive = rgb(1.0, 0.7, 0.2) }

local sun = Planet.new{ name = "sun", mesh = relief.mesh.sphere(1.3, 48, 24), material = glow, spin = 0.2 }
relief.point_light{ name = "sunlight", parent = sun, color = rgb(1, 0.95, 0.85), intensity = 2.0, ambient = 0.05,
                    attenuation = vec3(1, 0.02, 0.01) }

local earth_orbit = Orbit.new{ name = "earth orbit", speed = 0.5 }
local earth = Planet.new{ name = "earth", parent = earth_orbit, mesh = relief.mesh.sphere(0.6, 32, 16),
                          material = rock, position = vec3(3.4, 0, 0), spin = 2.0 }
local moon_orbit = Orbit.new{ name = "moon orbit", parent = earth_orbit, speed = 2.0 }
moon_orbit.position = earth.position
Moon.new{ name = "moon", parent = moon_orbit, mesh = relief.mesh.sphere(0.22, 24, 12), material = rock,
          position = vec3(0.9, 0, 0), spin = 1.0 }

relief.camera{ position = vec3(0, 3, 6), target = vec3(0.8, 0, 0), fov = math.rad(50) }
