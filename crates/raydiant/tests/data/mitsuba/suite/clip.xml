<scene version="3.0.0">
	<!-- clipping planes cutting geometry: the near plane opens a sphere (lit inside by a point light), the far plane cuts the floor and hides the back wall, so the sky shows through -->
	<default name="spp" value="64"/>
	<default name="res" value="32"/>
	<integrator type="path"/>
	<sensor type="perspective">
		<float name="fov" value="50"/>
		<float name="near_clip" value="4.3"/>
		<float name="far_clip" value="8"/>
		<transform name="to_world">
			<lookat origin="0, 1.2, 5" target="0, 0.9, 0" up="0, 1, 0"/>
		</transform>
		<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
		<film type="hdrfilm">
			<integer name="width" value="$res"/>
			<integer name="height" value="$res"/>
			<rfilter type="box"/>
		</film>
	</sensor>
	<shape type="rectangle">
		<transform name="to_world"><scale value="6"/><rotate x="1" angle="-90"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.7, 0.5"/></bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world"><scale value="6"/><translate y="2" z="-4"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.3, 0.3"/></bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0.3" y="0.9" z="0.5"/>
		<float name="radius" value="0.8"/>
		<bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.8, 0.4"/></bsdf></bsdf>
	</shape>
	<emitter type="point">
		<point name="position" x="0.3" y="0.9" z="0.5"/>
		<rgb name="intensity" value="1, 1, 1"/>
	</emitter>
	<emitter type="point">
		<point name="position" x="-2" y="4" z="3"/>
		<rgb name="intensity" value="20, 20, 20"/>
	</emitter>
	<emitter type="constant"><rgb name="radiance" value="0.2, 0.25, 0.4"/></emitter>
</scene>
