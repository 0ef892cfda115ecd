-- Fifty coloured point lights over a normal-mapped floor with a ring of spheres: the renderer has
-- no fixed light limit. Each light bobs at its own phase.

local floor_material = relief.material{
  diffuse_texture = relief.texture.brick_diffuse(),
  normal_texture = relief.texture.brick_normal(),
  specular = rgb(0.3, 0.3, 0.3),
  shininess = 16,
}
relief.model{ name = "floor", mesh = relief.mesh.plane(12, 12), material = floor_material }

local ball = relief.mesh.sphere(0.45, 32, 16)
local white = relief.material{ diffuse = rgb(0.8, 0.8, 0.8), specular = rgb(0.6, 0.6, 0.6), shininess = 64 }
for i = 0, 7 do
  local a = i / 8 * 2 * math.pi
  relief.model{ name = "ball " .. i, mesh = ball, material = white, position = vec3(3 * math.cos(a), 0.45, 3 * math.sin(a)) }
end

-- A hue on the colour wheel as linear RGB.
local function hue(h)
  local function c(offset) return 0.5 + 0.5 * math.cos(2 * math.pi * (h + offset)) end
  return rgb(c(0), c(2 / 3), c(1 / 3))
end

local lights = {}
local COUNT = 50
for i = 1, COUNT do
  local a = i / COUNT * 2 * math.pi
  local r = 1.5 + 3.5 * ((i * 7) % COUNT) / COUNT
  local light = relief.point_light{
    name = "light " .. i,
    position = vec3(r * math.cos(a), 0.6, r * math.sin(a)),
    color = hue(i / COUNT),
    intensity = 0.8,
    ambient = 0.002,
    attenuation = vec3(1, 0.7, 1.8),
  }
  lights[i] = { entity = light, base = light.position, phase = a * 3 }
end

relief.camera{ position = vec3(0, 7, 9), target = vec3(0, 0, 0), fov = math.rad(45) }

function update(dt, t)
  for _, l in ipairs(lights) do
    local p = l.base
    l.entity.position = vec3(p.x, 0.35 + 0.3 * math.sin(t * 2 + l.phase), p.z)
  end
end
