<scene version="3.0.0">
	<!-- reflectances given as wavelength:value pairs (reduced to RGB) -->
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
		<bsdf type="diffuse"><spectrum name="reflectance" value="400:0.8, 550:0.3, 700:0.5"/></bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0" y="1" z="0"/>
		<float name="radius" value="1"/>
		<bsdf type="diffuse"><spectrum name="reflectance" value="400:0.2, 500:0.6, 600:0.7, 700:0.3"/></bsdf>
	</shape>
	<emitter type="constant"><rgb name="radiance" value="0.3, 0.3, 0.3"/></emitter>
	<shape type="rectangle">
		<transform name="to_world"><scale value="0.75"/><rotate x="1" angle="90"/><translate x="1" y="3.5"/></transform>
		<emitter type="area"><rgb name="radiance" value="8, 8, 7"/></emitter>
	</shape>
</scene>
