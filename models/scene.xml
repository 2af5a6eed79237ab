<mujoco model="twowheel scene">
  <include file="twowheel.xml"/>

  <!-- Offscreen buffer for 1920x1080 video frames. -->
  <visual>
    <global offwidth="1920" offheight="1080" azimuth="120" elevation="-25"/>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <!-- Shadow map 1024 px a side, not MuJoCo's 4096: on software GL its pass costs the same
         whatever the frame size; 0.75x the CPU per two-view frame (0.68x at load 5), the frames
         51.7 dB from the 4096 ones, 0.03% of pixels (shadow edges) off by more than 8 levels
         (benchmarks/frame_settings.py, load 0.9). The floor's reflectance is drawn only where
         asked: videos leave it out by default (VideoOptions.reflection). -->
    <quality shadowsize="1024"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512"
             height="3072"/>
    <!-- Checker squares of 2 m (measured against the top view's scale bar: MuJoCo maps texrepeat
         0.5 with texuniform to one square per 2 m) to read distances off the video. -->
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="0.5 0.5"
              reflectance="0.1"/>
  </asset>

  <worldbody>
    <light pos="0 0 20" dir="0 0 -1" directional="true"/>
    <!-- 100 m x 100 m floor: the paper's figures span about +-10 m. -->
    <geom name="floor" size="50 50 0.05" type="plane" material="groundplane"/>
    <!-- Top-down over the origin: at 32 m with fovy 45 deg it sees a ~26 m square. -->
    <camera name="top" pos="0 0 32" xyaxes="1 0 0 0 1 0" fovy="45"/>
    <!-- trackcom in the world body follows the whole model's centre of mass (the vehicle). -->
    <camera name="track" mode="trackcom" pos="-6 -9 7" xyaxes="0.832 -0.555 0 0.3 0.45 0.84"/>
  </worldbody>
</mujoco>
