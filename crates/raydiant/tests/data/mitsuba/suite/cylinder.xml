<scene version="3.0.0">
	<!-- an open cylinder (seen into: its inside is the back of a one-sided BSDF) and a twosided one -->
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
	<shape type="cylinder">
		<point name="p0" x="-1" y="0" z="0"/><point name="p1" x="-1" y="1.2" z="0.5"/><float name="radius" value="0.5"/>
		<bsdf type="diffuse"><rgb name="reflectance" value="0.9, 0.6, 0.2"/></bsdf>
	</shape>
	<shape type="cylinder">
		<transform name="to_world"><scale x="0.4" y="0.4" z="1.3"/><rotate x="1" angle="-70"/><translate x="1" y="0.1"/></transform>
		<bsdf type="twosided"><bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.6, 0.9"/></bsdf></bsdf>
	</shape>
	<emitter type="constant"><rgb name="radiance" value="0.3, 0.3, 0.3"/></emitter>
	<shape type="rectangle">
		<transform name="to_world"><scale value="0.75"/><rotate x="1" angle="90"/><translate x="1" y="3.5"/></transform>
		<emitter type="area"><rgb name="radiance" value="8, 8, 7"/></emitter>
	</shape>
</scene>
