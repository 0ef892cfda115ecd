-- The built-in demo (the thesis's Picture 13) as a script: two brick cubes under a point light
-- that orbits in front of them. The left cube has the diffuse map only; the right one adds the
-- tangent-space normal map made from the same brick height field.
--
--   relief render examples/demo.lua --out demo.png
--   relief render examples/demo.lua --frames 24 --fps 3 --out orbit.png

local bricks = relief.texture.brick_diffuse()
local bumps = relief.texture.brick_normal()

local flat = relief.material{ diffuse_texture = bricks, specular = rgb(0.35, 0.35, 0.35), shininess = 24 }
local mapped = relief.material{
  diffuse_texture = bricks,
  normal_texture = bumps,
  normal_mode = "tangent",
  specular = rgb(0.35, 0.35, 0.35),
  shininess = 24,
}

local cube = relief.mesh.cube(1.4)
local turn = quat.from_axis_angle(vec3(0, 1, 0), -0.6)
relief.model{ name = "left", mesh = cube, material = flat, position = vec3(-1.3, 0, 0), rotation = turn }
relief.model{ name = "right", mesh = cube, material = mapped, position = vec3(1.3, 0, 0), rotation = turn }

local lamp = relief.point_light{
  name = "lamp",
  color = rgb(1.0, 0.95, 0.88),
  intensity = 1.6,
  ambient = 0.06,
  attenuation = vec3(1.0, 0.07, 0.02), -- constant, linear, quadratic
}

relief.camera{ position = vec3(0, 1.7, 5.2), target = vec3(0, -0.05, 0), fov = math.rad(40), near = 0.1, far = 50 }

-- One orbit every 8 seconds, the same path as the built-in demo's light.
local PERIOD = 8.0
local function light_position(t)
  local a = t / PERIOD * 2 * math.pi
  return vec3(2.6 * math.sin(a), 1.6 + 0.6 * math.cos(2 * a), 2.4 + 0.8 * math.cos(a))
end

lamp.position = light_position(0)

function update(dt, t)
  lamp.position = light_position(t)
end
