-- The demo's bricks four ways, side by side under a lamp sweeping across them: a normal map, bump
-- mapping from the heights the map was made from, parallax occlusion with self-shadowing, and
-- real displaced geometry refined for the camera (finer near it, coarser far off and at grazing
-- angles). Seen from low and to the side, where the methods differ most.
--
--   relief render examples/surface_detail.lua --out bricks.png
--   relief view examples/surface_detail.lua     (F3 cycles one method over every tile)

local colour = relief.texture.brick_diffuse()
local normals = relief.texture.brick_normal()
local heights = relief.texture.brick_height()

-- The normal map was made with a slope of 3 per unit of height per texel, 256 texels across; on
-- a tile 1.6 wide that is a relief 3 · 1.6 / 256 deep, which the height-mapped tiles share.
local DEPTH = 3 * 1.6 / 256

local function bricks(fields)
  local m = { diffuse_texture = colour, specular = rgb(0.3, 0.3, 0.3), shininess = 24 }
  for k, v in pairs(fields) do
    m[k] = v
  end
  return relief.material(m)
end

local tiles = {
  { "normal map", bricks{ normal_texture = normals, normal_mode = "tangent" } },
  { "bump", bricks{ height_texture = heights, height_scale = DEPTH, surface_detail = "bump" } },
  {
    "parallax occlusion",
    bricks{
      height_texture = heights,
      height_scale = DEPTH,
      surface_detail = "parallax-occlusion",
      parallax_shadows = true,
    },
  },
  {
    "displacement",
    bricks{
      height_texture = heights,
      height_scale = DEPTH,
      surface_detail = "displacement",
      displacement_levels = 7,
      displacement_edge_pixels = 3,
    },
  },
}

local tile = relief.mesh.quad(1.6, 1.6)
for i, t in ipairs(tiles) do
  relief.model{ name = t[1], mesh = tile, material = t[2], position = vec3((i - 2.5) * 1.7, 0, 0) }
end

local lamp = relief.point_light{
  name = "lamp",
  color = rgb(1.0, 0.92, 0.8),
  intensity = 1.5,
  ambient = 0.05,
  attenuation = vec3(1.0, 0.1, 0.05),
}

relief.camera{ position = vec3(1.6, 1.2, 5.2), target = vec3(0.6, -0.1, 0), fov = math.rad(50) }

-- Across the row and back every 10 seconds, low over the tiles so the bricks cast their shadows.
local PERIOD = 10.0
function update(dt, t)
  local a = t / PERIOD * 2 * math.pi
  lamp.position = vec3(3.2 * math.sin(a), 0.9, 0.7)
end
update(0, 0)
