-- A normal-mapped brick wall lit by a warm point light circling in front of it, close enough
-- that every brick's bevel catches the light in turn, plus a dim cool fill light.
--
--   relief render examples/orbit_light.lua --frames 16 --fps 4 --out wall.png

local wall_material = relief.material{
  diffuse_texture = relief.texture.brick_diffuse(),
  normal_texture = relief.texture.brick_normal(),
  normal_mode = "tangent",
  specular = rgb(0.4, 0.4, 0.4),
  shininess = 32,
}
relief.model{ name = "wall", mesh = relief.mesh.quad(4, 4), material = wall_material }

relief.camera{ position = vec3(0, 0, 4.2), target = vec3(0, 0, 0), fov = math.rad(50) }

local lamp = relief.point_light{
  name = "orbiting lamp",
  color = rgb(1.0, 0.85, 0.6),
  intensity = 1.8,
  ambient = 0.04,
  attenuation = vec3(1, 0.2, 0.25),
}
relief.directional_light{ name = "fill", direction = vec3(0.3, -0.2, -1), color = rgb(0.25, 0.3, 0.45) }

local RADIUS, HEIGHT, SPEED = 1.4, 0.6, 1.2 -- scene units, scene units, radians per second

function update(dt, t)
  local a = t * SPEED
  lamp.position = vec3(RADIUS * math.cos(a), RADIUS * math.sin(a), HEIGHT)
end
update(0, 0)
