<scene version="3.0.0">
	<!-- a twosided diffuse card lit from its back and seen from its front, and a one-sided card seen from behind -->
	<default name="spp" value="64"/>
	<default name="res" value="32"/>
	<integrator type="path"/>
	<sensor type="perspective">
		<float name="fov" value="40"/>
		<transform name="to_world">
			<lookat origin="0, 2, 6" target="0, 0.5, 0" up="0, 1, 0"/>
		</transform>
		<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
		<film type="hdrfilm">
			<integer name="width" value="$res"/>
			<integer name="height" value="$res"/>
			<rfilter type="box"/>
		</film>
	</sensor>
	<shape type="rectangle">
		<transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.6, 0.5"/></bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world"><scale x="0.8" y="1"/><rotate y="1" angle="200"/><translate x="-1" y="1"/></transform>
		<bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.9, 0.2, 0.2"/></bsdf></bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world"><scale x="0.8" y="1"/><rotate y="1" angle="160"/><translate x="1" y="1"/></transform>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.2, 0.9"/></bsdf>
	</shape>
	<emitter type="constant"><rgb name="radiance" value="0.2, 0.2, 0.2"/></emitter>
	<shape type="rectangle">
		<transform name="to_world"><scale value="0.75"/><rotate x="1" angle="90"/><translate x="1" y="3.5"/></transform>
		<emitter type="area"><rgb name="radiance" value="8, 8, 7"/></emitter>
	</shape>
</scene>
